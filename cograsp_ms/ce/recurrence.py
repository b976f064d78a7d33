"""Bi-GRUs over padded sequences: several stepped together when gradients are needed, a
compiled loop when they are not.

Why. On a CPU a GRU's cost is its loop of small per-time-step operations, not arithmetic:
the CE model's four set encoders and its context GRU take about 460 sequential steps per
batch, and ranking a scenario of m candidates steps three GRUs m times each way.
- With gradients (training), `bigrus` steps every direction of every GRU given to it in
  one loop (a batched matmul per step), with the input projections of all time steps
  computed up front, so a batch costs as many steps as its longest sequence; the
  recurrence has a hand-written backward (`_Recurrence`) that accumulates the weight
  gradients in one matmul after the loop instead of one per step.
- Without gradients, a batch of at most COMPILED_MAX_BATCH sequences (ranking: one) feeds
  the same input projections to a numba loop (`_states`): a step is one small
  matrix-vector product and the gates, without the dispatch of a dozen tensor operations
  that `nn.GRU`'s own loop pays per step (m = 450, one core: a set GRU 15.6 -> 4.4 ms, the
  context GRU 27.6 -> 15.4 ms). A larger batch (validation) is one matrix product per step
  in `nn.GRU`, which beats a loop of matrix-vector products there.
Both compute `nn.GRU`'s own equations with the module's own parameters (checkpoints are
unchanged), in float32, to the modules' outputs within rounding.

Sequences are (B, L, I) batch-first, padded beyond their `lengths` (None: all L); outputs
(B, L, 2H) are zero at padded steps and the backward direction never sees the padding.
"""

from __future__ import annotations

import numba
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence, pad_packed_sequence

COMPILED_MAX_BATCH = 2
"""Largest batch the compiled loop runs (measured: at 4 to 8 sequences `nn.GRU` catches up)."""


def bigrus(grus: list[nn.GRU], inputs: list[torch.Tensor], lengths: list[torch.Tensor | None] | None = None) -> list[torch.Tensor]:
    """Outputs of each one-layer bidirectional batch-first `grus[k]` over `inputs[k]`."""
    lengths = lengths or [None] * len(grus)
    if not torch.is_grad_enabled():
        return [_inferred(g, x, n) for g, x, n in zip(grus, inputs, lengths)]
    if len({x.shape[0] for x in inputs}) == 1 and len({g.hidden_size for g in grus}) == 1:
        return _stepped(grus, inputs, lengths, _Recurrence.apply)
    return [_module(g, x, n) for g, x, n in zip(grus, inputs, lengths)]


def _inferred(gru: nn.GRU, x: torch.Tensor, lengths: torch.Tensor | None) -> torch.Tensor:
    """Without gradients: the compiled loop for a small float32 batch, else the module."""
    if x.shape[0] <= COMPILED_MAX_BATCH and x.dtype == torch.float32:
        return _stepped([gru], [x], [lengths], _compiled)[0]
    return _module(gru, x, lengths)


def _module(gru: nn.GRU, x: torch.Tensor, lengths: torch.Tensor | None) -> torch.Tensor:
    if lengths is None or bool((lengths == x.shape[1]).all()):
        return gru(x)[0]
    packed = pack_padded_sequence(x, lengths.cpu(), batch_first=True, enforce_sorted=False)
    return pad_packed_sequence(gru(packed)[0], batch_first=True, total_length=x.shape[1])[0]


def _reversed_index(lengths: torch.Tensor, L: int) -> torch.Tensor:
    """(B, L) time indices that reverse each sequence within its length (padding stays)."""
    t = torch.arange(L)[None]
    return torch.where(t < lengths[:, None], lengths[:, None] - 1 - t, t)


def _stepped(grus: list[nn.GRU], inputs: list[torch.Tensor], lengths: list[torch.Tensor | None], recurrence) -> list[torch.Tensor]:
    """The GRUs' outputs, their recurrences run together by `recurrence` (gi, w, b) -> h."""
    B = inputs[0].shape[0]
    L = max(x.shape[1] for x in inputs)
    projected, w_hh, b_hh, reverse = [], [], [], []
    for gru, x, n in zip(grus, inputs, lengths):
        n = torch.full((B,), x.shape[1]) if n is None else n
        back = _reversed_index(n, x.shape[1])
        reverse.append((back, n))
        for suffix, seq in (("", x), ("_reverse", x.gather(1, back[..., None].expand_as(x)))):
            gi = F.linear(seq, getattr(gru, "weight_ih_l0" + suffix), getattr(gru, "bias_ih_l0" + suffix))
            projected.append(F.pad(gi, (0, 0, 0, L - x.shape[1])))
            w_hh.append(getattr(gru, "weight_hh_l0" + suffix).T)
            b_hh.append(getattr(gru, "bias_hh_l0" + suffix))
    gi = torch.stack(projected)  # (D, B, L, 3H), D = 2 * len(grus)
    w, b = torch.stack(w_hh), torch.stack(b_hh)[:, None]  # (D, H, 3H), (D, 1, 3H)
    out = recurrence(gi, w, b)  # (D, B, L, H)
    results = []
    for k, (x, (back, n)) in enumerate(zip(inputs, reverse)):
        Lk = x.shape[1]
        forward, backward = out[2 * k, :, :Lk], out[2 * k + 1, :, :Lk]
        backward = backward.gather(1, back[..., None].expand_as(backward))
        valid = (torch.arange(Lk)[None] < n[:, None])[..., None]
        results.append(torch.cat([forward, backward], dim=-1) * valid)
    return results


class _Recurrence(torch.autograd.Function):
    """States h (D, B, L, H) of D independent GRU recurrences over input projections
    gi (D, B, L, 3H) (gates r, z, n as in nn.GRU, input bias included), with recurrent
    weights w (D, H, 3H) (weight_hh transposed) and biases b (D, 1, 3H), from h = 0."""

    @staticmethod
    def forward(ctx, gi, w, b):
        D, B, L, three_h = gi.shape
        H = three_h // 3
        h = gi.new_zeros(D, B, H)
        gates, candidates = gi[..., : 2 * H].unbind(2), gi[..., 2 * H :].unbind(2)
        steps = []  # (h_{t-1}, r, z, n, a_n) of every step, what the backward needs
        for t in range(L):
            a_gates, a_n = torch.baddbmm(b, h, w).split([2 * H, H], dim=-1)
            r, z = torch.sigmoid_(gates[t] + a_gates).chunk(2, dim=-1)
            n = torch.tanh_(torch.addcmul(candidates[t], r, a_n))
            steps.append((h, r, z, n, a_n))
            h = torch.lerp(n, h, z)  # n + z (h - n)
        h_prev, r, z, n, a_n = (torch.stack(xs, dim=2) for xs in zip(*steps))
        states = torch.cat([h_prev[:, :, 1:], h[:, :, None]], dim=2)
        ctx.save_for_backward(w, h_prev, r, z, n, a_n)
        return states

    @staticmethod
    def backward(ctx, grad):
        w, h_prev, r, z, n, a_n = ctx.saved_tensors
        L = grad.shape[2]
        # d(pre-activation)/d(h_t) per gate, all steps at once: da_t = dh_t * m_t per gate
        dn = (1 - z) * (1 - n * n)  # dh -> tanh pre-activation
        m = torch.stack([dn * a_n * r * (1 - r), (h_prev - n) * z * (1 - z), dn * r], dim=3).unbind(2)  # (D, B, 3, H) per step
        z_t, grads, w_t = z.unbind(2), grad.unbind(2), w.transpose(1, 2)
        D, B, H = grads[0].shape
        das, dhs = [None] * L, [None] * L
        dh = grads[L - 1]
        for t in range(L - 1, -1, -1):
            da = (dh[:, :, None] * m[t]).view(D, B, 3 * H)
            das[t], dhs[t] = da, dh
            if t > 0:
                dh = torch.baddbmm(torch.addcmul(grads[t - 1], dh, z_t[t]), da, w_t)
        da, dh = torch.stack(das, dim=2), torch.stack(dhs, dim=2)
        d_gi = torch.cat([da[..., : 2 * H], dh * dn], dim=-1)
        d_w = torch.bmm(h_prev.reshape(D, -1, H).transpose(1, 2), da.reshape(D, -1, 3 * H))
        d_b = da.sum(dim=(1, 2))[:, None]
        return d_gi, d_w, d_b


def _compiled(gi: torch.Tensor, w: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """`_Recurrence`'s forward, without gradients, by the compiled loop."""
    return torch.from_numpy(_states(gi.contiguous().numpy(), w.contiguous().numpy(), b[:, 0].contiguous().numpy()))


@numba.njit(cache=True)
def _states(gi, w, b):
    """h (D, B, L, H) of the recurrences (arguments as `_Recurrence`'s, float32, b as
    (D, 3H)), in float32; the matrix-vector product runs along w's rows, contiguous, so
    it vectorises."""
    D, B, L, three_h = gi.shape
    H = three_h // 3
    out = np.empty((D, B, L, H), dtype=np.float32)
    h = np.empty(H, dtype=np.float32)
    a = np.empty(three_h, dtype=np.float32)
    one = np.float32(1.0)
    for d in range(D):
        for s in range(B):
            h[:] = 0.0
            for t in range(L):
                a[:] = b[d]
                for k in range(H):
                    hk = h[k]
                    for j in range(three_h):
                        a[j] += hk * w[d, k, j]
                for j in range(H):
                    r = one / (one + np.exp(-(gi[d, s, t, j] + a[j])))
                    z = one / (one + np.exp(-(gi[d, s, t, H + j] + a[H + j])))
                    n = np.tanh(gi[d, s, t, 2 * H + j] + r * a[2 * H + j])
                    out[d, s, t, j] = n + z * (h[j] - n)
                h[:] = out[d, s, t]
    return out
