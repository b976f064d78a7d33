"""Dataset generation speed on one core: scenarios per minute, split into rendering the map,
finding the candidates and labelling every pair.

Runs the two per-scenario functions of cograsp_ms/dataset/record.py in this process on
scenarios drawn (seeded) from a split, the renderer's one-off start-up excluded and
reported apart. Prints one JSON object.
Run (one core): taskset -c 0 .venv/bin/python benchmarks/generate_speed.py [--split train] [--scenarios 8] [--seed 0]
"""

import argparse
import json
import time

import numpy as np

from cograsp_ms.dataset.record import MapRenderer, label_record
from cograsp_ms.dataset.splits import load_split
from cograsp_ms.planning.planner import FAST
from cograsp_ms.provenance import provenance


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--split", default="train")
    parser.add_argument("--scenarios", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    split = load_split(args.split)
    rng = np.random.default_rng(args.seed)
    chosen = [split.scenarios[k] for k in rng.choice(len(split.scenarios), size=min(args.scenarios, len(split.scenarios)), replace=False)]
    renderer = MapRenderer()
    start = time.perf_counter()
    renderer.render(chosen[0])
    startup = time.perf_counter() - start
    rows = []
    for entry in chosen:
        _, render_seconds = renderer.render(entry)
        record = label_record(entry, FAST)
        rows.append(
            dict(
                key=entry.key(),
                m=len(record["G"]),
                render_s=render_seconds,
                candidates_s=record["candidate_seconds"],
                label_s=record["label_seconds"],
            )
        )
    renderer.close()
    total = sum(r["render_s"] + r["candidates_s"] + r["label_s"] for r in rows)
    mean = {k: float(np.mean([r[k] for r in rows])) for k in ("render_s", "candidates_s", "label_s")}
    print(
        json.dumps(
            {
                "split": split.name,
                "scenarios": len(rows),
                "scenarios_per_minute_per_core": 60 * len(rows) / total,
                "mean_seconds": mean,
                "label_seconds_p95": float(np.percentile([r["label_s"] for r in rows], 95)),
                "renderer_startup_s": startup,
                "per_scenario": rows,
                "provenance": provenance(planner_config=FAST, seed=args.seed),
            }
        )
    )


if __name__ == "__main__":
    main()
