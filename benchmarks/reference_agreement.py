"""Completeness check: fast labels against the slow reference planner.

The reference plans on a lattice of twice the resolution in x, y and yaw, without the
single-robot pruning (every pair is searched), with the same swing refinement. Pairs are
sampled across shipped scenarios among those that need planning (different handles,
bases not overlapping at the grasp, grasps that can hold the object): an equal share per
scenario, topped up from the others where a scenario has too few. Prints one JSON object
with the agreement, the disagreements both ways and how many pairs needed a swing.
Run: .venv/bin/python benchmarks/reference_agreement.py [--pairs 300] [--seed 0]
"""

import argparse
import json
import time
from dataclasses import asdict

import numpy as np

from cograsp_ms import robot_model, specs
from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.planning.planner import FAST, REFERENCE, TransportPlanner
from cograsp_ms.provenance import provenance
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario

SCENARIOS = [("train_a", "long_bar"), ("train_b", "rect_panel"), ("train_a", "rect_panel"), ("train_b", "long_bar"),
             ("eval", "t_panel"), ("eval", "triangle"), ("eval", "asym_panel"), ("lab", "lab_bar"),
             ("train_a", "long_bar"), ("eval", "triangle")]  # fmt: skip


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pairs", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    start = time.perf_counter()
    pools = []
    for scene, obj in SCENARIOS:
        spec = specs.load_scene(scene)
        scenario = Scenario.load(scene, obj, int(rng.integers(len(spec.tables))), int(rng.integers(spec.orientations)))
        cands = grasp_candidates(scenario)
        fast = TransportPlanner(scenario, cands, FAST)
        eligible = [(i, j) for i in range(len(cands)) for j in range(i + 1, len(cands)) if fast.screen(i, j) in (None, Reason.SINGLE_ROBOT_BLOCKED)]
        feet = [robot_model.footprint_polygon(c.base_pose) for c in cands]
        assert all(not feet[i].intersects(feet[j]) for i, j in eligible)
        pools.append((scenario, cands, fast, [eligible[k] for k in rng.permutation(len(eligible))]))
    share = [0] * len(pools)
    while sum(share) < args.pairs and any(n < len(p[3]) for n, p in zip(share, pools)):
        for k, p in enumerate(pools):
            if share[k] < len(p[3]) and sum(share) < args.pairs:
                share[k] += 1
    rows = []
    for k, n in enumerate(share):
        scenario, cands, fast, eligible = pools[k]
        pools[k] = None  # one scenario's lattices at a time: the reference's are 8x larger
        ref = TransportPlanner(scenario, cands, REFERENCE)
        for i, j in eligible[:n]:
            f, f_reason = fast.plan(i, j)
            r, r_reason = ref.plan(i, j)
            rows.append(dict(scene=scenario.scene.name, object=scenario.obj.name, table=scenario.table, yaw=round(scenario.yaw, 4),
                             pair=[i, j], fast=f is not None, reference=r is not None, fast_reason=f_reason, reference_reason=r_reason))  # fmt: skip
    fast_only = [r for r in rows if r["fast"] and not r["reference"]]
    ref_only = [r for r in rows if r["reference"] and not r["fast"]]
    print(json.dumps({
        "pairs": len(rows),
        "agreement": 1 - (len(fast_only) + len(ref_only)) / len(rows),
        "feasible_fast": sum(r["fast"] for r in rows),
        "feasible_reference": sum(r["reference"] for r in rows),
        "swing_fast": sum(r["fast_reason"] == "ok_swing" for r in rows),
        "swing_reference": sum(r["reference_reason"] == "ok_swing" for r in rows),
        "fast_only": fast_only,
        "reference_only": ref_only,
        "seconds": round(time.perf_counter() - start, 1),
        "provenance": provenance(fast_config=asdict(FAST), reference_config=asdict(REFERENCE), seed=args.seed),
    }))


if __name__ == "__main__":
    main()
