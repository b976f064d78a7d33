"""Real-time factor of full-physics executions without rendering.

Prints one JSON object: {"runs", "sim_seconds", "wall_seconds", "real_time_factor"}.
Wall time counts the executor's stepping only (not planning or environment creation).
Run (one core): taskset -c 0 .venv/bin/python benchmarks/execute_speed.py [--runs 2]
"""

import argparse
import json

import numpy as np

from cograsp_ms.execution import execute_pair
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.provenance import provenance
from cograsp_ms.scenario import Scenario


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=2)
    args = parser.parse_args()
    scenario = Scenario.load("lab", "lab_bar", 0, 0)
    oracle = FeasibilityOracle(scenario)
    feasible = np.argwhere(oracle.label_all().S)
    sim = wall = 0.0
    for i, j in feasible[: args.runs]:
        result, _ = execute_pair(scenario, int(i), int(j), oracle=oracle)
        sim, wall = sim + result.sim_seconds, wall + result.wall_seconds
    print(
        json.dumps(
            {
                "runs": int(min(args.runs, len(feasible))),
                "sim_seconds": sim,
                "wall_seconds": wall,
                "real_time_factor": sim / wall,
                "provenance": provenance(scenario, oracle.planner.config),
            }
        )
    )


if __name__ == "__main__":
    main()
