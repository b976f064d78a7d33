"""A* over the SE(2) lattice for a formation whose free cells are the AND of masks.

Moves: the 8 planar neighbours at fixed yaw and one yaw step either way (wrapping).
Cost: planar length plus `yaw_radius` times the turned angle (the arc a point that far
from the object centre sweeps). Heuristic: planar distance to the goal disc (admissible).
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
def astar(free_a, free_b, free_c, start, goal_x, goal_y, goal_radius, x0, y0, step, yaw_step, yaw_radius):
    """Flat cell indices of a path from `start` (t, iy, ix) to any cell within
    `goal_radius` of the goal point, or an empty array. A cell is free when all three
    masks are nonzero there."""
    nt, ny, nx = free_a.shape
    n = nt * ny * nx
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=np.uint8)
    capacity = 4 * n
    keys = np.empty(capacity)
    vals = np.empty(capacity, dtype=np.int64)
    t0, y0i, x0i = start
    s = (t0 * ny + y0i) * nx + x0i
    empty = np.empty(0, dtype=np.int64)
    if not (free_a[t0, y0i, x0i] and free_b[t0, y0i, x0i] and free_c[t0, y0i, x0i]):
        return empty
    g[s] = 0.0
    size = _push(keys, vals, 0, 0.0, s)
    dxs = np.array([1, -1, 0, 0, 1, 1, -1, -1, 0, 0])
    dys = np.array([0, 0, 1, -1, 1, -1, 1, -1, 0, 0])
    dts = np.array([0, 0, 0, 0, 0, 0, 0, 0, 1, -1])
    costs = np.array([step, step, step, step, step * 1.41421356, step * 1.41421356, step * 1.41421356, step * 1.41421356,
                      yaw_radius * yaw_step, yaw_radius * yaw_step])  # fmt: skip
    while size > 0:
        _, cur, size = _pop(keys, vals, size)
        if closed[cur]:
            continue
        closed[cur] = 1
        t = cur // (ny * nx)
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
        for k in range(10):
            jx, jy, jt = ix + dxs[k], iy + dys[k], (t + dts[k]) % nt
            if jx < 0 or jy < 0 or jx >= nx or jy >= ny:
                continue
            nxt = (jt * ny + jy) * nx + jx
            if closed[nxt] or not (free_a[jt, jy, jx] and free_b[jt, jy, jx] and free_c[jt, jy, jx]):
                continue
            cand = g[cur] + costs[k]
            if cand < g[nxt]:
                g[nxt] = cand
                parent[nxt] = cur
                qx, qy = x0 + jx * step, y0 + jy * step
                h = max(np.sqrt((qx - goal_x) ** 2 + (qy - goal_y) ** 2) - goal_radius, 0.0)
                if size >= capacity:
                    return empty
                size = _push(keys, vals, size, cand + h, nxt)
    return empty
