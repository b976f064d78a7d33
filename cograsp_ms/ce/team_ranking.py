"""From the CE affinity matrix to the triples of candidates worth planning, best first
(the paper's N-robot extension, Sec. III-E, for N = 3).

The paper's affinity of a centre c and a context tuple P = (j, k) is the mean of the
context embeddings dotted with the centre's, A(c, P) = (A[c, j] + A[c, k]) / 2 in terms
of the two-robot matrix A = E_center E_context^T: the same networks score pairs and
triples, so a two-robot checkpoint ranks triples unchanged. The robots are identical, so
a triple {a, b, c} is one attempt and, as a pair is (ranking.py), it is scored by the mean
over its choices of centre: (A(a, {b, c}) + A(b, {a, c}) + A(c, {a, b})) / 3, which is
the mean of its three pair scores P = (A + A^T) / 2.

Enumerating the m^3 / 6 triples costs a second at m = 150; the top k are found exactly
without it: a triple scores at most its best pair, so pairs are visited from the best
down, each completed by every third candidate (a vector over m), and the visit stops once
a pair scores below the k-th best triple found. Same-handle pairs (-inf) never enter a
triple; ties go to the smaller indices, so a ranking is reproducible.
"""

from __future__ import annotations

import numpy as np

from cograsp_ms.ce.ranking import best_first, pair_scores


def triple_scores(A) -> np.ndarray:
    """(m, m) pair scores P = (A + A^T) / 2 (-inf on same-handle pairs and the diagonal)."""
    A = np.asarray(A, dtype=float)
    P = (A + A.T) / 2
    np.fill_diagonal(P, -np.inf)
    return P


def ranked_triples(A, k: int) -> list[tuple[int, int, int]]:
    """The k best triples (a < b < c) of candidates on three different handles, best
    first (fewer if fewer exist)."""
    P = triple_scores(A)
    i, j, s = pair_scores(A)
    found: dict[tuple[int, int, int], float] = {}
    kth = -np.inf
    for e in best_first(s):
        a, b, edge = int(i[e]), int(j[e]), float(s[e])
        if len(found) >= k and edge < kth:
            break  # every triple not yet seen has all its pairs below the k-th best triple
        total = _completed(P, a, b)
        third = np.flatnonzero(np.isfinite(total))
        for c in third[best_first(total[third])[:k]]:
            found.setdefault(tuple(sorted((a, b, int(c)))), float(total[c]))
        if len(found) >= k:
            kth = np.partition(np.array(list(found.values())), len(found) - k)[len(found) - k]
    ranked = sorted(found.items(), key=lambda item: (-item[1], item[0]))
    return [triple for triple, _ in ranked[:k]]


def _completed(P: np.ndarray, a: int, b: int) -> np.ndarray:
    """(m,) scores of the triples {a, b, c} (a < b) for every c, summed in the order of the
    sorted triple as `every_triple` sums them, so equal triples get equal floats."""
    c = np.arange(len(P))
    x, y, z = np.where(c < a, c, a), np.where(c < a, a, np.where(c < b, c, b)), np.where(c < b, b, c)
    return (P[x, y] + P[x, z] + P[y, z]) / 3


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
