"""From an affinity matrix to the pairs worth planning, best first.

The robots are identical, so (i, j) and (j, i) are one attempt: unordered pairs are
ranked, and the k best are k distinct pairs (a top-k over the entries of A would spend
attempts on both orders of one pair). A pair's score combines its two entries, by
default their mean: the objective trains a row of A only for centres that have a
feasible partner, so the other rows are arbitrary, and the maximum of the two entries
lets such an untrained row outrank the true pair (on the separable toy set of
tests/test_ce.py: top-1 12 % with "max", 100 % with "mean"). Each pair is returned as
(centre, context) in the order of its larger entry. Same-handle pairs (-inf) are never
returned; ties go to the smaller indices, so a ranking is reproducible.
"""

from __future__ import annotations

import numpy as np
import torch

PAIR_SCORES = {"mean": lambda a, b: (a + b) / 2, "max": np.maximum}


def pair_scores(A, score: str = "mean") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i, j, score) of every unordered pair i < j of different handles."""
    A = np.asarray(A, dtype=float)
    i, j = np.triu_indices(len(A), 1)
    s = PAIR_SCORES[score](A[i, j], A[j, i])
    keep = np.isfinite(s)
    return i[keep], j[keep], s[keep]


def ranked_pairs(A, k: int | None = None, score: str = "mean") -> list[tuple[int, int]]:
    A = np.asarray(A, dtype=float)
    i, j, s = pair_scores(A, score)
    if k is not None and k < len(s):
        keep = s >= -np.partition(-s, k - 1)[k - 1]  # every pair tied with the k-th stays, so ties break by index below
        i, j, s = i[keep], j[keep], s[keep]
    order = np.argsort(-s, kind="stable")[:k]  # pairs come in (i, j) order, so ties go to the smaller indices
    i, j = i[order], j[order]
    flip = A[i, j] < A[j, i]
    return list(zip(np.where(flip, j, i).tolist(), np.where(flip, i, j).tolist()))


def rank(model, image: torch.Tensor, V: torch.Tensor, G: torch.Tensor, handle: torch.Tensor, k: int | None = None) -> list[tuple[int, int]]:
    """The model's pairs for a scenario, best first (all of them, or the best k)."""
    return ranked_pairs(model.affinity(image, V, G, handle).numpy(), k)
