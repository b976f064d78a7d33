"""Demonstration files: time and bytes per demonstration, and how far replaying the
actions drifts from the recorded states.

Records demonstrations of a split's first scenarios (`cograsp demos`, state observations)
into a temporary folder, then replays them with ManiSkill's replay tool (`cograsp
replay`, state observations): by actions from the episode's reset (the tool's default),
and by actions from the first recorded env state (`--use-first-env-state`). Drift is the
distance between the object's replayed and recorded positions, per step.

Prints one JSON object: {"demonstrations", "seconds_per_demo", "cpu_seconds_per_demo",
"bytes_per_episode", "steps_per_episode", "action_replay", "first_state_replay", "provenance"}.
Run (one core): taskset -c 0 .venv/bin/python benchmarks/demos.py [--split smoke --limit 3 --per-scenario 2]
"""

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from cograsp_ms.dataset.splits import load_split
from cograsp_ms.demos.collect import DemoOptions, collect
from cograsp_ms.demos.replay import replay
from cograsp_ms.provenance import provenance


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--split", default="smoke")
    parser.add_argument("--limit", type=int, default=3)
    parser.add_argument("--per-scenario", type=int, default=2)
    parser.add_argument("--seed", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        options = DemoOptions(per_scenario=args.per_scenario, limit=args.limit, seed=args.seed, workers=1)
        summary = collect(load_split(args.split), folder, options)
        traj = Path(summary["trajectory"])
        steps = [e["elapsed_steps"] for e in json.loads(traj.with_suffix(".json").read_text())["episodes"]]
        drift = {
            name: replay(traj, "state", use_first_env_state=first, quiet=True)
            for name, first in (("action_replay", False), ("first_state_replay", True))
        }
    print(
        json.dumps(
            {
                **{k: summary[k] for k in ("demonstrations", "seconds_per_demo", "cpu_seconds_per_demo", "bytes_per_episode")},
                "steps_per_episode": float(np.mean(steps)) if steps else None,
                **{
                    name: {k: r[k] for k in ("episodes", "replay_successes", "object_drift_max_m", "object_final_error_max_m")}
                    for name, r in drift.items()
                },
                "provenance": provenance(split=args.split, limit=args.limit, per_scenario=args.per_scenario, seed=args.seed),
            }
        )
    )


if __name__ == "__main__":
    main()
