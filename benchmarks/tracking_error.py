"""Tracking error in full physics: how far the object and the bases run from their plan.

Executes planner-feasible pairs of the shipped training scenes (or, with --tight, of the
tight scenes of common.py), sampled as
execute_agreement.py samples them (--pairs of any kind, then --swinging more that the
refinement plans with a swing; a pair is run once), and pools the executor's per-step
errors against the TOPP-RA-timed plan. Prints one JSON object: for rigid carries,
swinging carries and all, per phase (lift, carry, swing, lower) and over all phases, the
max, p50, p95 and p99 of the object's and the bases' planar position and yaw error; each
run's outcome and maxima; provenance. `--loop both` runs every pair with and without
the executor's closed loop on the object (before and after closing it), keyed
closed_loop / open_loop.
Run (one core): nice taskset -c 0 .venv/bin/python benchmarks/tracking_error.py [--pairs 30] [--swinging 10] [--seed 0]
    [--loop closed|open|both] [--tight]
"""

import argparse
import itertools
import json
import sys
import time

import numpy as np

from cograsp_ms.execution import execute_pair
from cograsp_ms.policies.transport_executor import PHASES, Tracking
from cograsp_ms.reasons import Reason
from common import TIGHT, TRAINING_SCENARIOS, feasible_pairs, pair_row, provenance

STATS = ("max", "p50", "p95", "p99")


def distribution(tracking: Tracking) -> dict:
    """Per phase and over all phases: steps and the STATS of every tracked error."""
    parts = {"all": tracking, **{p: tracking.select(tracking.phase == p) for p in PHASES}}
    return {name: {"steps": len(part.phase), **part.distribution(STATS)} for name, part in parts.items() if len(part.phase)}


def sampled(args):
    """common.Samples: --pairs of any kind, then --swinging swinging ones."""
    seen = set()
    streams = [(args.pairs, False), (args.swinging, True)]
    entries = TIGHT if args.tight else TRAINING_SCENARIOS
    for n, swinging in streams:
        only = Reason.OK_SWING if swinging else None
        fresh = (s for s in feasible_pairs(entries, np.random.default_rng(args.seed), only) if key(s) not in seen)
        for sample in itertools.islice(fresh, n):
            seen.add(key(sample))
            yield sample


def key(sample) -> tuple:
    scenario, (i, j) = sample.scenario, sample.ids
    return scenario.scene.name, scenario.obj.name, scenario.table, round(scenario.yaw, 6), i, j


LOOPS = {"closed": [True], "open": [False], "both": [False, True]}
"""--loop: the executor with its closed loop on the object, without it, or each pair both ways."""


def report(runs: list[dict], tracks: dict[str, list[Tracking]]) -> dict:
    """Outcomes and tracking-error distributions of one executor setting."""
    pooled = {kind: Tracking.concatenate(parts) for kind, parts in tracks.items() if parts}
    pooled["all"] = Tracking.concatenate([t for parts in tracks.values() for t in parts])
    return {
        "executions": len(runs),
        "rigid": len(tracks["rigid"]),
        "swinging": len(tracks["swinging"]),
        "succeeded": sum(r["success"] for r in runs),
        "failures": [r for r in runs if not r["success"]],
        "tracking": {kind: distribution(t) for kind, t in pooled.items()},
        "runs": runs,
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pairs", type=int, default=30, help="planner-feasible pairs of any kind")
    parser.add_argument("--swinging", type=int, default=10, help="further pairs planned with a swing")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--loop", choices=sorted(LOOPS), default="closed", help="object feedback in the executor")
    parser.add_argument("--tight", action="store_true", help="sample the tight scenes instead of the training ones")
    args = parser.parse_args()
    start = time.perf_counter()
    settings = {feedback: ([], {"rigid": [], "swinging": []}) for feedback in LOOPS[args.loop]}
    for scenario, oracle, i, j, plan, *_ in sampled(args):
        for feedback, (runs, tracks) in settings.items():
            result, _ = execute_pair(scenario, i, j, oracle=oracle, object_feedback=feedback)
            tracks["swinging" if plan.swings else "rigid"].append(result.tracking)
            summary = {k: v for k, v in result.to_json().items() if k != "tracking_by_phase"}
            runs.append(
                dict(
                    **pair_row(scenario, i, j),
                    swings=plan.swings,
                    object_feedback=feedback,
                    **summary,
                )
            )
            print(json.dumps(runs[-1]), flush=True, file=sys.stderr)
    print(
        json.dumps(
            {
                **{("closed_loop" if feedback else "open_loop"): report(*setting) for feedback, setting in settings.items()},
                "wall_seconds": round(time.perf_counter() - start, 1),
                "provenance": provenance(pairs=args.pairs, swinging=args.swinging, seed=args.seed, loop=args.loop, tight=args.tight),
            }
        )
    )


if __name__ == "__main__":
    main()
