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
    gives, by the (several times faster) unstable one, then each run of equal scores put
    back in index order (float32 sums do collide: 87 of 94,500 pairs at m = 450)."""
    order = np.argsort(-s)
    ranked = s[order]
    tied = np.flatnonzero(ranked[1:] == ranked[:-1])
    if len(tied):
        at = np.union1d(tied, tied + 1)  # the positions of every run, in rank order
        order[at] = order[at][np.lexsort((order[at], -ranked[at]))]
    return order


ORDERED_FIRST = 1024
"""Pairs a ranking orders when it is made; the rest are ordered when one of them is first
read (a caller mostly stops within the first few, and ordering all 94,500 pairs of m = 450
costs about 7 ms more than the best 1024)."""


def oriented_best(A: np.ndarray, i: np.ndarray, j: np.ndarray, s: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(centres, contexts) of the best k of the pairs (i, j) scored s, best first."""
    if k < len(s):
        keep = s >= -np.partition(-s, k - 1)[k - 1]  # every pair tied with the k-th stays, so ties break by index below
        i, j, s = i[keep], j[keep], s[keep]
    order = best_first(s)[:k]  # pairs come in (i, j) order, so ties go to the smaller indices
    i, j = i[order], j[order]
    flip = A[i, j] < A[j, i]
    return np.where(flip, j, i), np.where(flip, i, j)


class RankedPairs(Sequence):
    """Pairs (centre, context), best first, as ranked_pairs orders them; a pair becomes a
    tuple only when it is read, and the pairs past the first ORDERED_FIRST are ordered only
    when one of them is (a caller mostly reads the first few of m^2 / 2)."""

    def __init__(self, A: np.ndarray, i: np.ndarray, j: np.ndarray, s: np.ndarray, k: int | None):
        self._scored = A, i, j, s
        self._len = len(s) if k is None else min(k, len(s))
        self._first, self._second = oriented_best(*self._scored, min(self._len, ORDERED_FIRST))

    def _ordered(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(centres, contexts), ordered at least up to the n-th pair."""
        if n > len(self._first):
            self._first, self._second = oriented_best(*self._scored, self._len)
        return self._first, self._second

    def __len__(self) -> int:
        return self._len

    def __getitem__(self, k):
        if isinstance(k, slice):
            read = range(*k.indices(self._len))
            first, second = self._ordered(max(read[0], read[-1]) + 1 if read else 0)
            return list(zip(first[k].tolist(), second[k].tolist()))
        first, second = self._ordered(k + 1 if k >= 0 else self._len)
        return int(first[k]), int(second[k])

    def __iter__(self):
        n = len(self._first)
        yield from zip(self._first.tolist(), self._second.tolist())
        if n < self._len:
            first, second = self._ordered(self._len)
            yield from zip(first[n:].tolist(), second[n:].tolist())

    def __eq__(self, other) -> bool:
        return isinstance(other, Sequence) and list(self) == list(other)

    def __repr__(self) -> str:
        return f"RankedPairs({self[:5]}{', ...' if len(self) > 5 else ''}; {len(self)} pairs)"


def ranked_pairs(A, k: int | None = None, score: str = "mean") -> RankedPairs:
    A = np.asarray(A, dtype=float)
    return RankedPairs(A, *pair_scores(A, score), k)


def rank(model, image: torch.Tensor, V: torch.Tensor, G: torch.Tensor, handle: torch.Tensor, k: int | None = None) -> RankedPairs:
    """The model's pairs for a scenario, best first (all of them, or the best k)."""
    return ranked_pairs(model.affinity(image, V, G, handle).numpy(), k)
