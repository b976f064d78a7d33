"""Labelling speed of the feasibility oracle on shipped training scenarios (or, with
--tight, on the tight scenes of common.py).

Prints one JSON object: {"scenarios", "pairs", "ms_per_pair_median", "ms_per_pair_p95",
"seconds_per_scenario_mean", "seconds_per_scenario_p95", "cpu_seconds_per_scenario_mean",
"cpu_seconds_per_scenario_p95", "feasible_fraction", "swinging_pairs", "peak_rss_bytes",
"per_scenario": [...]}; "swinging_pairs" counts the
feasible ordered pairs only the formation-flexibility refinement found. Time per scenario
covers candidates, the shared C-space masks, every pair's screening/search and the
trajectory synthesis and dense verification of every feasible pair; per pair it is divided
by the m (m - 1) ordered pairs. "cpu_seconds" is the process's CPU time, which other
processes sharing the core do not inflate as they do the wall time. "peak_rss_bytes" (per
scenario: so far) is the process's peak resident memory; "labels_sha256" of a scenario is a
digest of its labels and reasons, to compare the labels of two versions. Each scenario's
line goes to stderr as it is done (a tight run takes an hour).
--clearances OBJECT BASE plans with those clearances (m) instead of the configured ones;
--radial labels with the radial refinement too (planner.RADIAL; "radial_pairs" counts the
feasible ordered pairs only it found).
--split NAME draws the scenarios from a split (e.g. generalization) instead.
Run: .venv/bin/python benchmarks/label_speed.py [--scenarios N] [--seed S] [--tight | --split NAME] [--clearances OBJECT BASE] [--radial]
"""

import argparse
import hashlib
import json
import sys
import time
from dataclasses import replace

import numpy as np

from cograsp_ms import specs
from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.dataset.record import peak_rss_bytes
from cograsp_ms.dataset.splits import load_split
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.planning.planner import FAST, RADIAL
from cograsp_ms.provenance import provenance
from cograsp_ms.scenario import Scenario
from common import TIGHT


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenarios", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    kind = parser.add_mutually_exclusive_group()
    kind.add_argument("--tight", action="store_true", help="label the tight scenes instead of the training ones")
    kind.add_argument("--split", help="draw the scenarios from this split (name or .json) instead")
    parser.add_argument("--clearances", type=float, nargs=2, metavar=("OBJECT", "BASE"), help="object and base clearance (m)")
    parser.add_argument("--radial", action="store_true", help="label with the radial refinement too (planner.RADIAL)")
    args = parser.parse_args()
    config = RADIAL if args.radial else FAST
    if args.clearances is not None:
        config = replace(config, object_clearance=args.clearances[0], base_clearance=args.clearances[1])
    rng = np.random.default_rng(args.seed)
    split = None if args.split is None else load_split(args.split)
    drawn = None if split is None else rng.choice(len(split.scenarios), args.scenarios, replace=False)
    rows = []
    for k in range(args.scenarios):
        start, cpu = time.perf_counter(), time.process_time()
        if drawn is not None:
            entry = split.scenarios[int(drawn[k])]
            scenario, yaw = entry.load(), entry.yaw_index
        else:
            if args.tight:
                scene, obj = TIGHT[k % len(TIGHT)]
            else:
                scene, obj = ("train_a", "train_b")[k % 2], ("long_bar", "rect_panel")[(k // 2) % 2]
            spec = specs.load_scene(scene)
            table, yaw = int(rng.integers(len(spec.tables))), int(rng.integers(spec.orientations if args.tight else 24))
            scenario = Scenario.load(scene, obj, table, yaw)
        candidates = grasp_candidates(scenario)
        labels = FeasibilityOracle(scenario, config, candidates).label_all()
        seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
        m = len(candidates)
        pairs = m * (m - 1)
        rows.append(
            dict(
                scene=scenario.scene.name,
                object=scenario.obj.name,
                table=scenario.table,
                yaw=yaw,
                m=m,
                pairs=pairs,
                feasible=int(labels.S.sum()),
                seconds=round(seconds, 3),
                cpu_seconds=round(cpu, 3),
                ms_per_pair=1000 * seconds / max(pairs, 1),
                reasons=labels.reasons,
                labels_sha256=hashlib.sha256(labels.S.tobytes() + labels.codes.tobytes()).hexdigest(),
                peak_rss_bytes=peak_rss_bytes(),
            )
        )
        row = rows[-1]
        print(json.dumps({k: row[k] for k in ("scene", "object", "table", "yaw", "m", "feasible", "cpu_seconds")}), file=sys.stderr, flush=True)
    per_pair = np.array([r["ms_per_pair"] for r in rows])
    total_pairs = sum(r["pairs"] for r in rows)
    print(
        json.dumps(
            {
                "scenarios": len(rows),
                "pairs": total_pairs,
                "ms_per_pair_median": float(np.median(per_pair)),
                "ms_per_pair_p95": float(np.percentile(per_pair, 95)),
                "seconds_per_scenario_mean": float(np.mean([r["seconds"] for r in rows])),
                "seconds_per_scenario_p95": float(np.percentile([r["seconds"] for r in rows], 95)),
                "cpu_seconds_per_scenario_mean": float(np.mean([r["cpu_seconds"] for r in rows])),
                "cpu_seconds_per_scenario_p95": float(np.percentile([r["cpu_seconds"] for r in rows], 95)),
                "feasible_fraction": sum(r["feasible"] for r in rows) / max(total_pairs, 1),
                "swinging_pairs": sum(2 * r["reasons"].get("ok_swing", 0) for r in rows),
                "radial_pairs": sum(2 * r["reasons"].get("ok_radial", 0) for r in rows),
                "scenarios_without_feasible_pair": sum(r["feasible"] == 0 for r in rows),
                "peak_rss_bytes": peak_rss_bytes(),
                "per_scenario": rows,
                "provenance": provenance(planner_config=config, seed=args.seed, tight=args.tight),
            }
        )
    )


if __name__ == "__main__":
    main()
