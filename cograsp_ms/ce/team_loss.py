"""The paper's N-robot objective (Sec. III-E) for teams of three, negative sampling over tuples.

For a centre c, DC(c) are the context tuples P = (j, k) with {c, j, k} a feasible triple,
and N(c) tuples drawn uniformly from c's infeasible labelled triples, so that
|DC(c) u N(c)| = K = ceil(alpha * max_c |DC(c)|) as for pairs (loss.py). A tuple scores
e_P . e_center with e_P the mean of its two context embeddings (the paper's
(1 / (N - 1)) * sum of e_context), and the loss of c is the pair objective's
    -( sum_DC log p + |DC| / |N| * sum_N log(1 - p) ),  p = sigmoid(score / tau)
(loss.negative_sampling_loss). The context network embeds each centre's sequence of the
candidates its tuples name (ascending: the canonical order, as for pairs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch


@dataclass(frozen=True)
class TeamContexts:
    """Per centre (row): its context sequence and its tuples as positions in it."""

    index: torch.Tensor  # (B, L) candidate indices, ascending, padded with 0
    lengths: torch.Tensor  # (B,)
    tuples: torch.Tensor  # (B, T, 2) positions into the row's sequence, padded with 0
    positive: torch.Tensor  # (B, T) bool: the tuple is in DC
    count: torch.Tensor  # (B,) tuples in the row


def partners(triples: np.ndarray, feasible: np.ndarray, m: int) -> tuple[list[list], list[list]]:
    """(DC, infeasible) tuples (j, k), j < k, of every candidate, from labelled triples."""
    dc, bad = [[] for _ in range(m)], [[] for _ in range(m)]
    for (a, b, c), ok in zip(np.asarray(triples).tolist(), np.asarray(feasible).tolist()):
        for centre, pair in ((a, (b, c)), (b, (a, c)), (c, (a, b))):
            (dc if ok else bad)[centre].append(pair)
    return dc, bad


def team_context_size(dc: list[list], alpha: float) -> int:
    """K = ceil(alpha * max |DC|) (rounded first, as loss.context_size)."""
    return math.ceil(round(alpha * max((len(d) for d in dc), default=0), 9))


def sample_team_contexts(dc: list[list], bad: list[list], centres, K: int, rng: np.random.Generator) -> TeamContexts:
    """Every DC tuple of each centre and K - |DC| of its infeasible ones, drawn uniformly
    (all of them where fewer exist)."""
    rows = []
    for c in centres:
        negatives = [bad[c][n] for n in rng.choice(len(bad[c]), size=min(max(K - len(dc[c]), 0), len(bad[c])), replace=False)]
        rows.append((dc[c] + negatives, len(dc[c])))
    sequences = [sorted({j for pair in pairs for j in pair}) for pairs, _ in rows]
    B, L, T = len(rows), max(len(s) for s in sequences), max(len(p) for p, _ in rows)
    index, tuples = np.zeros((B, L), dtype=np.int64), np.zeros((B, T, 2), dtype=np.int64)
    positive = np.zeros((B, T), dtype=bool)
    for b, ((pairs, n_dc), seq) in enumerate(zip(rows, sequences)):
        index[b, : len(seq)] = seq
        where = {j: p for p, j in enumerate(seq)}
        tuples[b, : len(pairs)] = [[where[j], where[k]] for j, k in pairs]
        positive[b, :n_dc] = True
    lengths = torch.tensor([len(s) for s in sequences])
    count = torch.tensor([len(p) for p, _ in rows])
    return TeamContexts(torch.from_numpy(index), lengths, torch.from_numpy(tuples), torch.from_numpy(positive), count)


def tuple_scores(e_centre: torch.Tensor, e_context: torch.Tensor, tuples: torch.Tensor) -> torch.Tensor:
    """(B, T) e_P . e_center: e_centre (B, d) of each row's centre, e_context (B, L, d) of
    its sequence, tuples (B, T, 2) positions; e_P the mean of the tuple's two embeddings."""
    B, T, _ = tuples.shape
    picked = torch.gather(e_context, 1, tuples.reshape(B, 2 * T, 1).expand(-1, -1, e_context.shape[-1]))
    e_tuple = picked.reshape(B, T, 2, -1).mean(2)
    return (e_tuple * e_centre[:, None]).sum(-1)
