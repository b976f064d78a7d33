"""A* over the SE(2) lattice for a formation whose free cells are the AND of masks, with
optional swing modes per robot (formation flexibility).

State: (mode of robot a, mode of robot b, yaw, y, x). Each robot has a stack of masks,
one per swing mode (a rigid search has one mode each). Moves: the 8 planar neighbours
at fixed yaw and one yaw step either way (wrapping), all at fixed modes, plus one
robot's swing to the neighbouring mode in place (allowed if the new mode is free there
and the two modes keep the bases apart). Cost: planar length plus `yaw_radius` times the
turned angle (the arc a point that far from the object centre sweeps) plus the swing's
cost. Heuristic: planar distance to the goal disc (admissible).
"""

from __future__ import annotations

import numba
import numpy as np

@numba.njit(cache=True)
def _push(keys, vals, size, key, val):
    i = size
    keys[i] = key
    vals[i] = val
    while i > 0:
        parent = (i - 1) // 2
        if keys[parent] <= keys[i]:
            break
        keys[i], keys[parent] = keys[parent], keys[i]
        vals[i], vals[parent] = vals[parent], vals[i]
        i = parent
    return size + 1


@numba.njit(cache=True)
def _pop(keys, vals, size):
    key, val = keys[0], vals[0]
    size -= 1
    keys[0], vals[0] = keys[size], vals[size]
    i = 0
    while True:
        left, right, smallest = 2 * i + 1, 2 * i + 2, i
        if left < size and keys[left] < keys[smallest]:
            smallest = left
        if right < size and keys[right] < keys[smallest]:
            smallest = right
        if smallest == i:
            break
        keys[i], keys[smallest] = keys[smallest], keys[i]
        vals[i], vals[smallest] = vals[smallest], vals[i]
        i = smallest
    return key, val, size


@numba.njit(cache=True)
def astar(free, modes_a, modes_b, allowed, swing_a, swing_b, start, goal_x, goal_y, goal_radius, x0, y0, step, yaw_step, yaw_radius):
    """Flat state indices of a path from `start` (t, iy, ix, mode_a, mode_b) to any cell
    within `goal_radius` of the goal point, or an empty array. `free` (T, Y, X) is the
    object's mask, `modes_a`/`modes_b` (K, T, Y, X) the robots' per-mode masks, `allowed`
    (Ka, Kb) the mode pairs that keep the bases apart, `swing_a[m]`/`swing_b[m]` the cost
    of swinging between modes m and m + 1. A state index is
    ((mode_a * Kb + mode_b) * T + t) * Y * X + iy * X + ix."""
    nt, ny, nx = free.shape
    ka, kb = modes_a.shape[0], modes_b.shape[0]
    layer = nt * ny * nx
    n = ka * kb * layer
    g = np.full(n, np.inf, dtype=np.float32)
    parent = np.full(n, -1, dtype=np.int32)  # states fit: at most 25 modes x 2.2M cells x 8 (reference)
    closed = np.zeros(n, dtype=np.uint8)
    keys = np.empty(1 << 16)
    vals = np.empty(1 << 16, dtype=np.int64)
    empty = np.empty(0, dtype=np.int64)
    t0, y0i, x0i, a0, b0 = start
    if not (free[t0, y0i, x0i] and modes_a[a0, t0, y0i, x0i] and modes_b[b0, t0, y0i, x0i] and allowed[a0, b0]):
        return empty
    s = ((a0 * kb + b0) * nt + t0) * ny * nx + y0i * nx + x0i
    g[s] = 0.0
    size = _push(keys, vals, 0, 0.0, s)
    dxs = np.array([1, -1, 0, 0, 1, 1, -1, -1, 0, 0, 0, 0, 0, 0])
    dys = np.array([0, 0, 1, -1, 1, -1, 1, -1, 0, 0, 0, 0, 0, 0])
    dts = np.array([0, 0, 0, 0, 0, 0, 0, 0, 1, -1, 0, 0, 0, 0])
    das = np.array([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, -1, 0, 0])
    dbs = np.array([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, -1])
    diagonal = step * 1.41421356
    costs = np.array([step, step, step, step, diagonal, diagonal, diagonal, diagonal,
                      yaw_radius * yaw_step, yaw_radius * yaw_step, 0.0, 0.0, 0.0, 0.0])  # fmt: skip
    while size > 0:
        _, cur, size = _pop(keys, vals, size)
        if closed[cur]:
            continue
        closed[cur] = 1
        pair = cur // layer
        ma, mb = pair // kb, pair % kb
        t = (cur // (ny * nx)) % nt
        iy = (cur // nx) % ny
        ix = cur % nx
        px, py = x0 + ix * step, y0 + iy * step
        if (px - goal_x) ** 2 + (py - goal_y) ** 2 <= goal_radius * goal_radius:
            length = 0
            c = cur
            while c != -1:
                length += 1
                c = parent[c]
            path = np.empty(length, dtype=np.int64)
            c = cur
            for k in range(length - 1, -1, -1):
                path[k] = c
                c = parent[c]
            return path
        for k in range(14):
            jx, jy, jt, ja, jb = ix + dxs[k], iy + dys[k], (t + dts[k]) % nt, ma + das[k], mb + dbs[k]
            if jx < 0 or jy < 0 or jx >= nx or jy >= ny or ja < 0 or jb < 0 or ja >= ka or jb >= kb:
                continue
            nxt = ((ja * kb + jb) * nt + jt) * ny * nx + jy * nx + jx
            if closed[nxt] or not (free[jt, jy, jx] and modes_a[ja, jt, jy, jx] and modes_b[jb, jt, jy, jx] and allowed[ja, jb]):
                continue
            cost = costs[k]
            if das[k] != 0:
                cost = swing_a[min(ma, ja)]
            elif dbs[k] != 0:
                cost = swing_b[min(mb, jb)]
            cand = g[cur] + cost
            if cand < g[nxt]:
                g[nxt] = cand
                parent[nxt] = cur
                qx, qy = x0 + jx * step, y0 + jy * step
                h = max(np.sqrt((qx - goal_x) ** 2 + (qy - goal_y) ** 2) - goal_radius, 0.0)
                if size >= keys.shape[0]:
                    keys, vals = _grown(keys, vals)
                size = _push(keys, vals, size, cand + h, nxt)
    return empty


@numba.njit(cache=True)
def _grown(keys, vals):
    """The heap's arrays at twice the capacity (it grows with the search, not the lattice)."""
    bigger_keys = np.empty(2 * keys.shape[0])
    bigger_vals = np.empty(2 * vals.shape[0], dtype=np.int64)
    bigger_keys[: keys.shape[0]] = keys
    bigger_vals[: vals.shape[0]] = vals
    return bigger_keys, bigger_vals


def decode(states: np.ndarray, shape: tuple[int, int, int], modes_b: int) -> tuple[np.ndarray, ...]:
    """(t, iy, ix, mode_a, mode_b) arrays of flat state indices."""
    nt, ny, nx = shape
    pair, cell = np.divmod(states, nt * ny * nx)
    t, rem = np.divmod(cell, ny * nx)
    iy, ix = np.divmod(rem, nx)
    return t, iy, ix, pair // modes_b, pair % modes_b
