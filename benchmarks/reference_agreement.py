"""Completeness check: fast labels against the slow reference planner.

The reference plans on a lattice of twice the resolution in x, y and yaw, without the
single-robot pruning (every pair is searched). Pairs are sampled across shipped
scenarios among those that need planning (different handles, bases not overlapping at
the grasp). Prints one JSON object with the agreement and the disagreements both ways.
Run: .venv/bin/python benchmarks/reference_agreement.py [--pairs 300] [--seed 0]
"""

import argparse
import json
import time

import numpy as np

from cograsp_ms import robot_model, specs
from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.planning.planner import FAST, REFERENCE, TransportPlanner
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
    per = int(np.ceil(args.pairs / len(SCENARIOS)))
    rows, start = [], time.perf_counter()
    for scene, obj in SCENARIOS:
        spec = specs.load_scene(scene)
        scenario = Scenario.load(scene, obj, int(rng.integers(len(spec.tables))), int(rng.integers(spec.orientations)))
        cands = grasp_candidates(scenario)
        fast, ref = TransportPlanner(scenario, cands, FAST), TransportPlanner(scenario, cands, REFERENCE)
        candidates_pairs = [(i, j) for i in range(len(cands)) for j in range(i + 1, len(cands)) if fast.screen(i, j) in (None, "single_robot_blocked")]
        feet = [robot_model.footprint_polygon(c.base_pose) for c in cands]
        assert all(not feet[i].intersects(feet[j]) for i, j in candidates_pairs)
        chosen = [candidates_pairs[k] for k in rng.choice(len(candidates_pairs), size=min(per, len(candidates_pairs)), replace=False)]
        for i, j in chosen:
            f, f_reason = fast.plan(i, j)
            r, r_reason = ref.plan(i, j)
            rows.append(dict(scene=scene, object=obj, table=scenario.table, yaw=round(scenario.yaw, 4), pair=[i, j],
                             fast=f is not None, reference=r is not None, fast_reason=f_reason, reference_reason=r_reason))  # fmt: skip
    fast_only = [r for r in rows if r["fast"] and not r["reference"]]
    ref_only = [r for r in rows if r["reference"] and not r["fast"]]
    print(json.dumps({
        "pairs": len(rows),
        "agreement": 1 - (len(fast_only) + len(ref_only)) / len(rows),
        "feasible_fast": sum(r["fast"] for r in rows),
        "feasible_reference": sum(r["reference"] for r in rows),
        "fast_only": fast_only,
        "reference_only": ref_only,
        "seconds": round(time.perf_counter() - start, 1),
    }))


if __name__ == "__main__":
    main()
