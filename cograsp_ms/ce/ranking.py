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

from collections.abc import Sequence

import numpy as np
import torch

PAIR_SCORES = {"mean": lambda a, b: (a + b) / 2, "max": np.maximum}


def pair_scores(A, score: str = "mean") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i, j, score) of every unordered pair i < j of different handles."""
    A = np.asarray(A, dtype=float)
    i, j = np.triu_indices(len(A), 1)
    s = PAIR_SCORES[score](A, A.T).ravel().take(i * len(A) + j)
    keep = np.isfinite(s)
    return i[keep], j[keep], s[keep]


def best_first(s: np.ndarray) -> np.ndarray:
    """The order of scores `s` from the highest, ties in index order: what a stable sort
    gives, by the (several times faster) unstable one when no two scores are equal."""
    order = np.argsort(-s)
    ranked = s[order]
    if len(s) > 1 and not (ranked[1:] != ranked[:-1]).all():
        return np.argsort(-s, kind="stable")
    return order


class RankedPairs(Sequence):
    """Pairs (centre, context), best first, as ranked_pairs orders them; a pair becomes a
    tuple only when it is read (a caller mostly reads the first few of m^2 / 2)."""

    def __init__(self, first: np.ndarray, second: np.ndarray):
        self._first, self._second = first, second

    def __len__(self) -> int:
        return len(self._first)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return list(zip(self._first[k].tolist(), self._second[k].tolist()))
        return int(self._first[k]), int(self._second[k])

    def __iter__(self):
        return zip(self._first.tolist(), self._second.tolist())

    def __eq__(self, other) -> bool:
        return isinstance(other, Sequence) and list(self) == list(other)

    def __repr__(self) -> str:
        return f"RankedPairs({self[:5]}{', ...' if len(self) > 5 else ''}; {len(self)} pairs)"


def ranked_pairs(A, k: int | None = None, score: str = "mean") -> RankedPairs:
    A = np.asarray(A, dtype=float)
    i, j, s = pair_scores(A, score)
    if k is not None and k < len(s):
        keep = s >= -np.partition(-s, k - 1)[k - 1]  # every pair tied with the k-th stays, so ties break by index below
        i, j, s = i[keep], j[keep], s[keep]
    order = best_first(s)[:k]  # pairs come in (i, j) order, so ties go to the smaller indices
    i, j = i[order], j[order]
    flip = A[i, j] < A[j, i]
    return RankedPairs(np.where(flip, j, i), np.where(flip, i, j))


def rank(model, image: torch.Tensor, V: torch.Tensor, G: torch.Tensor, handle: torch.Tensor, k: int | None = None) -> RankedPairs:
    """The model's pairs for a scenario, best first (all of them, or the best k)."""
    return ranked_pairs(model.affinity(image, V, G, handle).numpy(), k)
