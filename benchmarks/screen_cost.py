"""What the `ce_screened` policy's screening costs, scenario by scenario, without physics.

For the first N scenarios of a split: the map is rendered, the CE model ranks the pairs,
then the ranking is walked through the planner's screens (query.screen) until `--k`
pairs pass, as the policy does. Reported per scenario: m, the seconds and CPU seconds of
that walk (the single-robot searches it triggers, each once per candidate), how many
candidates it checked, the rank in the plain ranking of each pair the screened one
tries, and the CE ranking's own seconds. Prints one JSON object.
Run: .venv/bin/python benchmarks/screen_cost.py --split generalization --limit 10 [--k 5] [--model PATH]
"""

import argparse
import json
import os
import time

import numpy as np
import torch

from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.ce.ranking import rank
from cograsp_ms.dataset.record import MapRenderer, model_inputs
from cograsp_ms.dataset.splits import load_split
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.policies.pair_policies import BUNDLED_MODEL, _model
from cograsp_ms.provenance import provenance


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--split", default="generalization")
    parser.add_argument("--limit", type=int, default=10)
    parser.add_argument("--k", type=int, default=5)
    parser.add_argument("--model", default=str(BUNDLED_MODEL))
    args = parser.parse_args()
    model, renderer, rows = _model(args.model), MapRenderer(), []
    for entry in load_split(args.split).scenarios[: args.limit]:
        scenario = entry.load()
        candidates = grasp_candidates(scenario)
        image = renderer.render(entry)[0]
        start = time.perf_counter()
        V, G, handle = model_inputs(scenario, candidates)
        with torch.inference_mode():
            ranking = rank(model, torch.from_numpy(image).permute(2, 0, 1), torch.from_numpy(V), torch.from_numpy(G), torch.from_numpy(handle))
        rank_s = time.perf_counter() - start
        oracle = FeasibilityOracle(scenario, candidates=candidates)
        start, cpu, kept = time.perf_counter(), time.process_time(), []
        for position, pair in enumerate(ranking):
            if oracle.screen(*pair) is None:
                kept.append(position + 1)
                if len(kept) == args.k:
                    break
        rows.append(
            {
                "scenario": entry.key(),
                "m": len(candidates),
                "rank_s": rank_s,
                "screen_s": time.perf_counter() - start,
                "screen_cpu_s": time.process_time() - cpu,
                "candidates_checked": len(oracle.planner._single),
                "plain_ranks_tried": kept,
            }
        )
        print(json.dumps(rows[-1]), flush=True)
    seconds = np.array([r["screen_cpu_s"] for r in rows])
    print(
        json.dumps(
            {
                "split": args.split,
                "scenarios": len(rows),
                "screen_cpu_s_median": float(np.median(seconds)),
                "screen_cpu_s_p90": float(np.percentile(seconds, 90)),
                "screen_cpu_s_max": float(seconds.max()),
                "rank_s_median": float(np.median([r["rank_s"] for r in rows])),
                "first_pass_at_plain_rank_1": sum(r["plain_ranks_tried"][:1] == [1] for r in rows),
                "load_average": os.getloadavg(),
                "provenance": provenance(model=args.model, k=args.k),
                "rows": rows,
            }
        )
    )


if __name__ == "__main__":
    main()
