"""Seconds to rank one scenario's candidate pairs with the CE model on one CPU core.

A synthetic scenario with m candidates (default 450, the generalization split's largest)
on 15 handles of a 24-vertex outline, and a 224 x 224 map: one `rank` call encodes the
map, embeds every candidate in both networks, forms A and orders the unordered pairs (the
best ranking.ORDERED_FIRST of them; the rest when first read, timed apart as the full order).
Weights do not change the cost, so the default model is untrained unless --model names a
checkpoint. Prints one JSON object: median and p90 of the whole call, and its parts (map
encoding alone, ranking A alone; the rest is the embedding networks), the whole call
with only the best 5 pairs returned, the process's CPU time beside the wall time, and the
load average, since other processes on the machine slow every wall-clock number down.
It also times the best 5 triples of the same A (team_ranking.py, for three robots) beside
enumerating every triple, the cost that ranking avoids.
Run: .venv/bin/python benchmarks/rank_speed.py [--m 450] [--repeats 30] [--model PATH] [--map-size N]
     .venv/bin/python benchmarks/rank_speed.py --m 150   (issue 25's triple-ranking size)
"""

import argparse
import json
import os
import time

import numpy as np
import torch

from cograsp_ms.ce.checkpoint import load_model
from cograsp_ms.ce.config import CEConfig
from cograsp_ms.ce.networks import CEModel
from cograsp_ms.ce.ranking import rank, ranked_pairs
from cograsp_ms.ce.team_ranking import every_triple, ranked_triples
from cograsp_ms.provenance import provenance

TARGET_SECONDS = 0.050
"""Issue 26: ranking m = 450 within 50 ms on one core."""


def scenario(m: int, seed: int = 0) -> tuple[torch.Tensor, ...]:
    rng = np.random.default_rng(seed)
    angle = np.linspace(-np.pi, np.pi, 24, endpoint=False)
    V = 0.15 * np.stack([np.cos(angle), 0.6 * np.sin(angle)], 1)
    handle = np.arange(m) % 15
    grasp = V[handle * 24 // 15]
    yaw = rng.uniform(-np.pi, np.pi, m)
    base = grasp + 0.065 * np.stack([np.cos(yaw), np.sin(yaw)], 1)
    G = np.concatenate([base, grasp, np.cos(yaw)[:, None], np.sin(yaw)[:, None]], 1)
    image = torch.from_numpy(rng.integers(0, 256, (3, 224, 224), dtype=np.uint8))
    return image, torch.tensor(V, dtype=torch.float32), torch.tensor(G, dtype=torch.float32), torch.from_numpy(handle)


def timed(fn, repeats: int) -> tuple[np.ndarray, np.ndarray]:
    """(wall seconds, CPU seconds of this process) per call: on a busy machine the wall time
    includes waiting for a core, the CPU time is close to what an idle core would take."""
    for _ in range(3):
        fn()
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return np.array(wall), np.array(cpu)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--m", type=int, default=450)
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--model", default=None)
    parser.add_argument("--map-size", type=int, default=None, help="override the model's map input size (untrained model only)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    if args.model:
        model, _ = load_model(args.model)
    else:
        model = CEModel(CEConfig(**({"map_size": args.map_size} if args.map_size else {}))).eval()
    image, V, G, handle = scenario(args.m)
    with torch.inference_mode():
        whole, whole_cpu = timed(lambda: rank(model, image, V, G, handle), args.repeats)
        top5, _ = timed(lambda: rank(model, image, V, G, handle, k=5), args.repeats)
        encode, encode_cpu = timed(lambda: model.map_features(image), args.repeats)
        A = model.affinity(image, V, G, handle).numpy()
    ordering, ordering_cpu = timed(lambda: ranked_pairs(A), args.repeats)
    full_order, _ = timed(lambda: ranked_pairs(A)[-1], args.repeats)
    triples, triples_cpu = timed(lambda: ranked_triples(A, 5), args.repeats)
    enumeration, _ = timed(lambda: every_triple(A), max(args.repeats // 10, 1))
    median = lambda x: float(np.median(x))  # noqa: E731
    print(
        json.dumps(
            {
                "m": args.m,
                "threads": 1,
                "map_size": model.config.map_size,
                "map_encoder": model.config.map_encoder,
                "seconds_median": median(whole),
                "seconds_p90": float(np.percentile(whole, 90)),
                "cpu_seconds_median": median(whole_cpu),
                "top5_seconds_median": median(top5),
                "map_encoding_seconds_median": median(encode),
                "map_encoding_cpu_seconds_median": median(encode_cpu),
                "ranking_seconds_median": median(ordering),
                "ranking_cpu_seconds_median": median(ordering_cpu),
                "full_order_seconds_median": median(full_order),
                "triples_top5_seconds_median": median(triples),
                "triples_top5_cpu_seconds_median": median(triples_cpu),
                "triples_enumeration_seconds_median": median(enumeration),
                "target_seconds": TARGET_SECONDS,
                "meets_target": bool(median(whole) <= TARGET_SECONDS),
                "load_average_1min": os.getloadavg()[0],
                "cpu_count": os.cpu_count(),
                "model": args.model,
                "provenance": provenance(),
            }
        )
    )


if __name__ == "__main__":
    main()
