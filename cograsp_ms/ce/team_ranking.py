"""From the CE affinity matrix to the triples of candidates worth planning, best first
(the paper's N-robot extension, Sec. III-E, for N = 3).

The paper's affinity of a centre c and a context tuple P = (j, k) is the mean of the
context embeddings dotted with the centre's, A(c, P) = (A[c, j] + A[c, k]) / 2 in terms
of the two-robot matrix A = E_center E_context^T: the same networks score pairs and
triples, so a two-robot checkpoint ranks triples unchanged. The robots are identical, so
a triple {a, b, c} is one attempt and, as a pair is (ranking.py), it is scored by the mean
over its choices of centre: (A(a, {b, c}) + A(b, {a, c}) + A(c, {a, b})) / 3, which is
the mean of its three pair scores P = (A + A^T) / 2.

Enumerating the m^3 / 6 triples costs 0.1 s at m = 150 and over a second at m = 450; the
top k are found exactly without it. A triple a < b < c is completed from its first pair
(a, b), which bounds it by P[a, b] plus a's and b's best pair scores with a candidate after
b. Pairs are visited from the highest bound down in blocks, each completed by every third
candidate as one matrix, and the visit stops once a bound falls below the k-th best triple
found. That bound is loose on a trained model (the bundled one scores opposite handles
high: many pairs score high, few triples do), so a tighter one, through each handle's best
scores with a and with b, screens a block's pairs before they are completed. Same-handle
pairs (-inf) never enter a triple; ties go to the smaller indices, so a ranking is
reproducible.
"""

from __future__ import annotations

import numpy as np


def triple_scores(A) -> np.ndarray:
    """(m, m) pair scores P = (A + A^T) / 2 (-inf on same-handle pairs and the diagonal)."""
    A = np.asarray(A, dtype=float)
    P = (A + A.T) / 2
    np.fill_diagonal(P, -np.inf)
    return P


BLOCK = 64
"""Pairs in the first block; each next one is twice as large, up to 64 * BLOCK (which bounds
a block's (pairs, m) matrix): a small first block settles a k-th best cheaply, the handle
bound screens most pairs of the larger ones out (the bundled model's best 5 at m = 450:
10 blocks, 528 of their 20,416 pairs completed)."""


def ranked_triples(A, k: int) -> list[tuple[int, int, int]]:
    """The k best triples (a < b < c) of candidates on three different handles, best
    first (fewer if fewer exist)."""
    P = triple_scores(A)
    m = len(P)
    a, b, bound = _first_pairs(P)
    handle_best = _handle_best(P)
    score, triple = np.empty(0), np.empty((0, 3), dtype=int)
    start, size = 0, BLOCK
    while start < len(bound):
        kth = score[-1] if len(score) == k else -np.inf
        if bound[start] < kth:
            break  # every triple not yet completed is bounded below the k-th best
        x, y = a[start : start + size], b[start : start + size]
        start, size = start + size, min(2 * size, 64 * BLOCK)
        near = ((P[x, y][:, None] + handle_best[x]) + handle_best[y]).max(axis=1) / 3 >= kth
        if not near.any():
            continue
        x, y = x[near], y[near]
        total = ((P[x, y][:, None] + P[x]) + P[y]) / 3
        total[np.arange(m) <= y[:, None]] = -np.inf  # c > b: each triple once, from its first pair
        flat = total.ravel()
        n = min(k, len(flat))
        kept = np.flatnonzero((flat >= np.partition(flat, len(flat) - n)[len(flat) - n]) & (flat > -np.inf))
        row, c = np.divmod(kept, m)  # the block's best k, and every triple tied with its k-th
        score = np.concatenate([score, flat[kept]])
        triple = np.concatenate([triple, np.stack([x[row], y[row], c], axis=1)])
        first = np.lexsort((*triple.T[::-1], -score))[:k]
        score, triple = score[first], triple[first]
    return [tuple(t) for t in triple.tolist()]


def _first_pairs(P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, bound) of the pairs a < b that complete some triple a < b < c, highest bound
    first: P[a, b] plus a's and b's best pair scores with a c > b, summed in the order
    `every_triple` sums a triple, so that (rounding being monotone) none exceeds its bound."""
    m = len(P)
    later = np.full((m, m), -np.inf)  # later[x, y]: x's best pair score with a candidate after y
    later[:, :-1] = np.maximum.accumulate(P[:, :0:-1], axis=1)[:, ::-1]
    bound = ((P + later) + np.diagonal(later)) / 3
    a, b = np.nonzero(np.triu(np.isfinite(bound), 1))
    bound = bound[a, b]
    order = np.argsort(-bound)
    return a[order], b[order], bound[order]


def _handle_best(P: np.ndarray) -> np.ndarray:
    """(m, handles): each candidate's best pair score with a handle's candidates, for the
    bound max over handles h of ((P[a, b] + best[a, h]) + best[b, h]) / 3 on the triples
    {a, b, c}, summed as `_first_pairs` sums. Any grouping of the candidates gives a valid
    bound; grouping by handle (the candidates sharing -inf entries) makes it tight, as a
    model scores a handle's candidates alike: for the bundled model at m = 450 it passes 394
    of the 17,168 pairs whose first bound passes the 5th best triple."""
    m = len(P)
    handle = np.where(np.isinf(P), np.arange(m), m).min(axis=1, initial=m)  # named by its first candidate
    order = np.argsort(handle, kind="stable")
    return np.maximum.reduceat(P[:, order], np.flatnonzero(np.diff(handle[order], prepend=-1)), axis=1)


def every_triple(A) -> tuple[np.ndarray, np.ndarray]:
    """((n, 3) triples a < b < c on three different handles, (n,) scores): the enumeration
    `ranked_triples` avoids (its tests and benchmarks/rank_speed.py compare the two)."""
    P = triple_scores(A)
    m = len(P)
    a, b, c = (x.ravel() for x in np.meshgrid(*[np.arange(m)] * 3, indexing="ij"))
    keep = (a < b) & (b < c)
    a, b, c = a[keep], b[keep], c[keep]
    score = (P[a, b] + P[a, c] + P[b, c]) / 3
    ok = np.isfinite(score)
    return np.stack([a[ok], b[ok], c[ok]], axis=1), score[ok]
