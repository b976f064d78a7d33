"""Planner vs physics: how many planner-feasible pairs really succeed in full physics.

Samples feasible pairs across the shipped training scenarios and executes each in
CoGraspTransport-v1 on the CPU backend (no rendering). Prints one JSON object with the
success rate and every run's reason and measured maxima. With --swinging only pairs that
the formation-flexibility refinement planned (a base swings about its handle) are run.
Run: .venv/bin/python benchmarks/execute_agreement.py [--pairs 30] [--seed 0] [--swinging]
"""

import argparse
import itertools
import json
import sys
import time

import numpy as np

from common import feasible_pairs, provenance
from cograsp_ms.execution import execute_pair


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pairs", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--swinging", action="store_true")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    runs, start = [], time.perf_counter()
    for scenario, oracle, i, j, plan in itertools.islice(feasible_pairs(rng, args.swinging), args.pairs):
        result, _ = execute_pair(scenario, i, j, oracle=oracle)
        runs.append(dict(scene=scenario.scene.name, object=scenario.obj.name, table=scenario.table, yaw=round(scenario.yaw, 4),
                         pair=[i, j], swings=plan.swings, **result.to_json()))  # fmt: skip
        print(json.dumps(runs[-1]), flush=True, file=sys.stderr)
    ok = [r for r in runs if r["success"]]
    print(json.dumps({
        "runs": len(runs),
        "swinging": sum(r["swings"] for r in runs),
        "success_rate": len(ok) / len(runs),
        "failures": [r for r in runs if not r["success"]],
        "max_slip_m": max(r["max_slip_m"] for r in runs),
        "sim_seconds": sum(r["sim_seconds"] for r in runs),
        "wall_seconds": round(time.perf_counter() - start, 1),
        "runs_detail": runs,
        "provenance": provenance(swinging_only=args.swinging),
    }))


if __name__ == "__main__":
    main()
