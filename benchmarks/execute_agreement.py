"""Planner vs physics: how many planner-feasible pairs really succeed in full physics.

Samples feasible pairs across the shipped training scenarios and executes each in
CoGraspTransport-v1 on the CPU backend (no rendering). Prints one JSON object with the
success rate and every run's reason and measured maxima. With --swinging only pairs that
the formation-flexibility refinement planned (a base swings about its handle) are run.
Run: .venv/bin/python benchmarks/execute_agreement.py [--pairs 30] [--seed 0] [--swinging]
"""

import argparse
import json
import time

import numpy as np

from cograsp_ms import specs
from cograsp_ms.execution import execute_pair
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.scenario import Scenario

SCENARIOS = [("train_a", "long_bar"), ("train_b", "rect_panel"), ("train_a", "rect_panel"), ("train_b", "long_bar")]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pairs", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--swinging", action="store_true")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    runs, start = [], time.perf_counter()
    while len(runs) < args.pairs:
        scene, obj = SCENARIOS[len(runs) % len(SCENARIOS)]
        spec = specs.load_scene(scene)
        scenario = Scenario.load(scene, obj, int(rng.integers(len(spec.tables))), int(rng.integers(spec.orientations)))
        oracle = FeasibilityOracle(scenario)
        m = len(oracle.candidates)
        for _ in range(5000 if args.swinging else 200):
            i, j = (int(v) for v in rng.choice(m, size=2, replace=False))
            plan, reason = oracle.plan(i, j)
            if plan is not None and (reason == "ok_swing" or not args.swinging):
                result, _ = execute_pair(scenario, i, j, oracle=oracle)
                runs.append(dict(scene=scene, object=obj, table=scenario.table, yaw=round(scenario.yaw, 4), pair=[i, j], swings=plan.swings, **result.to_json()))
                print(json.dumps(runs[-1]), flush=True, file=__import__("sys").stderr)
                break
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
    }))


if __name__ == "__main__":
    main()
