"""What letting two bases of a team swing (PlannerConfig.team_swing) adds, and costs.

For each scene and object of common.TEAM_DOORS at table 0 and each of --yaws, a uniform
sample of the triples that pass the planner's screens is planned rigid; those with no
rigid path are planned again with team_swing. Prints one JSON object: per scenario, the
triples planned, how many are feasible rigid and how many more with the swing (and the
reasons of the rest), and the CPU seconds a triple of each kind took.
Run: .venv/bin/python benchmarks/team_swing_gain.py [--triples 300] [--yaws 0 12] [--seed 0]
"""

import argparse
import json
import time
from collections import Counter
from dataclasses import replace

import numpy as np

from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.planning.planner import FAST
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario
from common import TEAM_DOORS, needs_planning, provenance


def scenario_gain(scene: str, obj: str, yaw: int, triples: int, rng: np.random.Generator) -> dict:
    scenario = Scenario.load(scene, obj, 0, yaw)
    rigid, swinging = FeasibilityOracle(scenario), FeasibilityOracle(scenario, replace(FAST, team_swing=True))
    sample = needs_planning(rigid.planner, 3, rng)
    sample = [sample[k] for k in sorted(rng.permutation(len(sample))[:triples])]
    reasons, again, cpu_rigid, cpu_swing = Counter(), Counter(), 0.0, 0.0
    for ids in sample:
        start = time.process_time()
        reason = rigid.plan(*ids)[1]
        cpu_rigid += time.process_time() - start
        reasons[reason.value] += 1
        if reason == Reason.NO_PATH:
            start = time.process_time()
            again[swinging.plan(*ids)[1].value] += 1
            cpu_swing += time.process_time() - start
    tried = sum(again.values())
    return {
        "scene": scene,
        "object": obj,
        "yaw": yaw,
        "candidates": len(rigid.candidates),
        "triples": len(sample),
        "rigid_reasons": dict(reasons),
        "feasible_rigid": reasons[Reason.OK.value],
        "no_path_rigid": tried,
        "with_team_swing": dict(again),
        "feasible_only_swinging": again[Reason.OK_SWING.value],
        "cpu_seconds_per_triple_rigid": round(cpu_rigid / max(len(sample), 1), 4),
        "cpu_seconds_per_no_path_triple_swinging": round(cpu_swing / max(tried, 1), 3),
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--triples", type=int, default=300, help="triples sampled per scenario")
    parser.add_argument("--yaws", type=int, nargs="+", default=[0, 12])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    start = time.perf_counter()
    rows = []
    for scene, obj in TEAM_DOORS:
        for yaw in args.yaws:
            rows.append(scenario_gain(scene, obj, yaw, args.triples, np.random.default_rng([args.seed, yaw])))
    out = {
        "scenarios": rows,
        "triples": sum(r["triples"] for r in rows),
        "feasible_rigid": sum(r["feasible_rigid"] for r in rows),
        "feasible_only_swinging": sum(r["feasible_only_swinging"] for r in rows),
        "wall_seconds": round(time.perf_counter() - start, 1),
        "provenance": provenance(replace(FAST, team_swing=True), triples=args.triples, yaws=args.yaws, seed=args.seed),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
