"""`cograsp dataset-info`: what a dataset file holds, and a contact sheet to look at it."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from cograsp_ms.dataset import store
from cograsp_ms.dataset.identity import dataset_identities, distinct_physical
from cograsp_ms.errors import InputError
from cograsp_ms.reasons import Reason
from cograsp_ms.specs import SpecError


def describe(path: str | Path, verify: bool = False) -> dict:
    """Counts, the m distribution, feasibility and the reasons histogram of a dataset, and
    how many physically distinct scenarios it holds (twins of a symmetric object count
    once; None when an object spec is not on this machine); for a three-robot dataset also
    its labelled triples and their reasons."""
    path = Path(path)
    if verify:
        store.verify(path)
    attrs = store.read_attrs(path)
    names = json.loads(attrs["reason_names"])
    feasible_codes = [k for k, name in enumerate(names) if Reason(name).feasible]  # the file's own codes
    histogram = np.zeros(len(names), dtype=np.int64)
    ms, feasible, pairs, empty = [], 0, 0, 0
    triples, triple_histogram, without_triple = 0, np.zeros(len(names), dtype=np.int64), 0
    try:
        with h5py.File(path, "r") as f:
            groups = [f["scenarios"][key] for key in f["scenarios"]] if "scenarios" in f else None
            if groups is None or len(groups) != int(attrs["scenarios"]):
                held = "no scenarios group" if groups is None else f"{len(groups)} scenario groups"
                raise SpecError(f"{path}: damaged dataset: {held}, not the {attrs['scenarios']} it records")
            for g in groups:
                S, reason = g["S"][()], g["reason"][()]
                m = len(S)
                off_diagonal = ~np.eye(m, dtype=bool)
                histogram += np.bincount(reason[off_diagonal].astype(np.int64), minlength=len(names))
                ms.append(m)
                feasible += int(S.sum())
                pairs += m * (m - 1)
                empty += int(not S.any())
                if "triple_reason" in g:
                    codes = g["triple_reason"][()].astype(np.int64)
                    triples += len(codes)
                    triple_histogram += np.bincount(codes, minlength=len(names))
                    without_triple += int(not np.isin(codes, feasible_codes).any())
    except (OSError, KeyError) as err:
        raise SpecError(f"{path}: damaged dataset ({type(err).__name__}: {' '.join(str(err).split())[:160]}); check it with --verify") from None
    ms = np.array(ms) if ms else np.zeros(1, dtype=int)
    try:
        physical = distinct_physical(dataset_identities(path))
    except InputError:
        physical = None
    return {
        "scenarios": int(attrs["scenarios"]),
        "physical_scenarios": physical,
        "split": attrs["split_name"],
        "content_sha256": attrs["content_sha256"],
        "m_min": int(ms.min()),
        "m_median": float(np.median(ms)),
        "m_max": int(ms.max()),
        "pairs": pairs,
        "feasible": feasible,
        "feasible_fraction": feasible / max(pairs, 1),
        "scenarios_without_feasible_pair": empty,
        "reasons": {names[k]: int(n) for k, n in enumerate(histogram) if n},
        "verified": verify,
        **(_teams(triples, triple_histogram, without_triple, names, feasible_codes) if triples else {}),
    }


def _teams(triples: int, histogram: np.ndarray, without: int, names: list[str], feasible_codes: list[int]) -> dict:
    feasible = int(histogram[feasible_codes].sum())
    return {
        "triples": triples,
        "feasible_triples": feasible,
        "feasible_triple_fraction": feasible / triples,
        "scenarios_without_feasible_triple": without,
        "triple_reasons": {names[k]: int(n) for k, n in enumerate(histogram) if n},
    }


def contact_sheet(path: str | Path, out: str | Path, count: int = 6) -> None:
    """Maps of `count` scenarios spread over the split (those with a feasible pair), with
    their candidates (base positions in the model frame) and one feasible pair drawn on them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cograsp_ms.plan_view import save_figure

    with h5py.File(path, "r") as f:
        groups = [f["scenarios"][k] for k in f["scenarios"]]
        pool = [g for g in groups if g["S"][()].any()] or groups
        chosen = pool[:: max(1, len(pool) // count)][:count]  # spread over the split
        cols = min(3, len(chosen))
        rows = (len(chosen) + cols - 1) // cols
        fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 4 * rows), squeeze=False)
        for ax in axes.flat:
            ax.axis("off")
        for ax, g in zip(axes.flat, chosen):
            image, G, S = g["map"][()], g["G"][()], g["S"][()]
            size = image.shape[0]
            # model frame -> pixels: image up = +x, right = -y (record.py)
            col = (1 - G[:, 1]) / 2 * size - 0.5
            row = (1 - G[:, 0]) / 2 * size - 0.5
            ax.imshow(image)
            ax.scatter(col, row, s=6, c="#1f77b4")
            if S.any():
                i, j = np.argwhere(S)[0]
                ax.scatter(col[[i, j]], row[[i, j]], s=40, c="#d62728", marker="x")
            ax.set_title(f"{g.attrs['key']}  m={len(G)}  feasible={int(S.sum())}", fontsize=8)
    save_figure(fig, out)
