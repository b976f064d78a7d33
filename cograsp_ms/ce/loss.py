"""The paper's weighted negative-sampling objective (Sec. IV-A, its Eq. with |DC| / |N|).

For a centre i, DC(i) are its feasible partners and N(i) negatives drawn uniformly from
the other candidates (neither i itself nor a candidate on i's handle, which can never be
a partner), so that |DC(i) u N(i)| = K = ceil(alpha * max_i |DC(i)|) over the scenario;
with p = sigmoid(e_context . e_center / tau) the loss of i is
    -( sum_DC log p + |DC| / |N| * sum_N log(1 - p) ).
A centre with empty DC contributes zero by this formula, so training batches hold only
centres with a feasible partner (train.py); the batch loss is the mean over its centres.
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F


def eligible(handle: np.ndarray) -> np.ndarray:
    """(m, m) bool: j can be i's partner (another handle, hence also j != i)."""
    return handle[:, None] != handle[None, :]


def context_size(S: np.ndarray, alpha: float) -> int:
    """K = ceil(alpha * max |DC|) (rounded first, so 1.1 * 10 is 11, not 12)."""
    return math.ceil(round(alpha * int(S.sum(1).max(initial=0)), 9))


def sample_contexts(S: np.ndarray, handle: np.ndarray, centres: np.ndarray, K: int, rng: np.random.Generator):
    """G_context = DC u N of each centre: (index (B, L), positive (B, L), lengths (B,)) as
    tensors, each row's indices ascending (the canonical order when S and handle are in
    it) and padded with index 0 beyond its length. Fewer than K - |DC| negatives exist only
    when the scenario has fewer candidates; then all are taken."""
    ok = eligible(handle)
    rows = []
    for i in centres:
        positives = np.flatnonzero(S[i] & ok[i])
        pool = np.flatnonzero(~S[i] & ok[i])
        negatives = rng.choice(pool, size=min(max(K - len(positives), 0), len(pool)), replace=False)
        rows.append(np.sort(np.concatenate([positives, negatives])))
    L = max(len(r) for r in rows)
    index = np.zeros((len(rows), L), dtype=np.int64)
    for b, r in enumerate(rows):
        index[b, : len(r)] = r
    lengths = np.array([len(r) for r in rows])
    positive = S[np.asarray(centres)[:, None], index] & (np.arange(L)[None] < lengths[:, None])
    return torch.from_numpy(index), torch.from_numpy(positive), torch.from_numpy(lengths)


def negative_sampling_loss(scores: torch.Tensor, positive: torch.Tensor, lengths: torch.Tensor, tau: float) -> torch.Tensor:
    """Mean over centres (rows) of the weighted objective; scores (B, L) are e_context . e_center."""
    valid = torch.arange(scores.shape[1])[None] < lengths[:, None]
    negative = valid & ~positive
    logits = scores / tau
    n_pos, n_neg = positive.sum(1), negative.sum(1)
    weight = n_pos / n_neg.clamp(min=1)
    pos_term = torch.where(positive, F.logsigmoid(logits), 0.0).sum(1)
    neg_term = torch.where(negative, F.logsigmoid(-logits), 0.0).sum(1)
    return -(pos_term + weight * neg_term).mean()
