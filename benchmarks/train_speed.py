"""Seconds per CE training epoch on one CPU core, on synthetic scenarios shaped like `train`'s.

Scenarios of m candidates (default 73, the `train` split's median) on 8 handles, about
23 % of pairs feasible (the split's fraction), a 224 x 224 map and the default
configuration (frozen ResNet18, whose features are cached before the first epoch). The
cost of an epoch is its optimizer steps, one per batch of up to 37 centres of one
scenario, plus validation; weights do not change it. `fit` is the function `cograsp train`
runs. Prints one JSON object: seconds per epoch (median over epochs), training steps per
epoch, milliseconds per step, and the 83-epoch time this gives for --scenarios training
scenarios (the `train` split has 403 at 70 %).
Run: .venv/bin/python benchmarks/train_speed.py [--scenarios 40] [--m 73] [--epochs 2]
"""

import argparse
import json
import os
import tempfile
import time

import numpy as np
import torch

from cograsp_ms.ce.config import CEConfig
from cograsp_ms.ce.data import TrainingScenario, training_scenario
from cograsp_ms.ce.train import fit
from cograsp_ms.provenance import provenance

TRAIN_SCENARIOS = 403


def scenario(m: int, seed: int) -> TrainingScenario:
    rng = np.random.default_rng(seed)
    angle = np.linspace(-np.pi, np.pi, 8, endpoint=False)
    V = 0.4 * np.stack([np.cos(angle), 0.3 * np.sin(angle)], 1)
    handle = np.arange(m) % 8
    yaw = rng.uniform(-np.pi, np.pi, m)
    base = V[handle] + 0.3 * np.stack([np.cos(yaw), np.sin(yaw)], 1)
    G = np.concatenate([base, V[handle], np.cos(yaw)[:, None], np.sin(yaw)[:, None]], 1)
    S = np.triu(rng.random((m, m)) < 0.26, 1)
    S = (S | S.T) & (handle[:, None] != handle[None, :])
    image = torch.from_numpy(rng.integers(0, 256, (3, 224, 224), dtype=np.uint8))
    V, G = torch.tensor(V, dtype=torch.float32), torch.tensor(G, dtype=torch.float32)
    return training_scenario(seed, image, V, G, torch.from_numpy(handle), torch.from_numpy(S))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenarios", type=int, default=40)
    parser.add_argument("--m", type=int, default=73)
    parser.add_argument("--epochs", type=int, default=2)
    args = parser.parse_args()
    train = [scenario(args.m, seed) for seed in range(args.scenarios)]
    val = [scenario(args.m, 10_000 + seed) for seed in range(max(1, args.scenarios // 4))]
    steps = sum(-(-int(s.canonical.S.any(1).sum()) // CEConfig.batch_size) for s in train)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        summary = fit(train, val, out, CEConfig(epochs=args.epochs), "0" * 64)
        total = time.perf_counter() - start
        with open(os.path.join(out, "metrics.csv")) as f:
            epoch_seconds = [float(line.split(",")[-1]) for line in f.read().splitlines()[1:]]
    per_epoch = float(np.median(epoch_seconds))
    print(
        json.dumps(
            {
                "scenarios": args.scenarios,
                "m": args.m,
                "epochs": summary["epochs"],
                "steps_per_epoch": steps,
                "seconds_per_epoch": round(per_epoch, 2),
                "ms_per_step": round(1000 * per_epoch / steps, 1),
                "seconds_total": round(total, 1),
                "minutes_83_epochs_train_split": round(83 * per_epoch * TRAIN_SCENARIOS / args.scenarios / 60, 1),
                "load_average": os.getloadavg()[0],
                "provenance": provenance(),
            }
        )
    )


if __name__ == "__main__":
    main()
