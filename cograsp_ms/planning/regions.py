"""Convex regions of free C-space, seeded automatically along a lattice path.

Walking the A* path, each region is grown as the axis-aligned box (in x, y, yaw) around
the longest run of path cells whose box contains only free lattice cells. Consecutive
boxes share their junction cell, so they overlap; a Bezier segment whose control points
stay in its box stays in it too (convex hull property). The paper picked IRIS seeds by
hand; here the path is the seed.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _box_free(free_a, free_b, free_c, t_lo, t_hi, y_lo, y_hi, x_lo, x_hi):
    nt = free_a.shape[0]
    for tt in range(t_lo, t_hi + 1):
        t = tt % nt
        for y in range(y_lo, y_hi + 1):
            for x in range(x_lo, x_hi + 1):
                if not (free_a[t, y, x] and free_b[t, y, x] and free_c[t, y, x]):
                    return False
    return True


@numba.njit(cache=True)
def grow_boxes(free_a, free_b, free_c, t_path, y_path, x_path, max_cells):
    """Split a path (unwrapped yaw indices) into runs whose cell boxes are free.

    Returns (junction indices into the path, boxes (k, 6) as t_lo, t_hi, y_lo, y_hi, x_lo, x_hi)."""
    n = t_path.shape[0]
    junctions = [0]
    boxes = []
    i = 0
    while i < n - 1:
        t_lo = t_hi = t_path[i]
        y_lo = y_hi = y_path[i]
        x_lo = x_hi = x_path[i]
        j = i
        box = (t_lo, t_hi, y_lo, y_hi, x_lo, x_hi)
        while j + 1 < n:
            nt_lo, nt_hi = min(t_lo, t_path[j + 1]), max(t_hi, t_path[j + 1])
            ny_lo, ny_hi = min(y_lo, y_path[j + 1]), max(y_hi, y_path[j + 1])
            nx_lo, nx_hi = min(x_lo, x_path[j + 1]), max(x_hi, x_path[j + 1])
            cells = (nt_hi - nt_lo + 1) * (ny_hi - ny_lo + 1) * (nx_hi - nx_lo + 1)
            if j > i and (cells > max_cells or not _box_free(free_a, free_b, free_c, nt_lo, nt_hi, ny_lo, ny_hi, nx_lo, nx_hi)):
                break
            t_lo, t_hi, y_lo, y_hi, x_lo, x_hi = nt_lo, nt_hi, ny_lo, ny_hi, nx_lo, nx_hi
            box = (t_lo, t_hi, y_lo, y_hi, x_lo, x_hi)
            j += 1
        junctions.append(j)
        boxes.append(box)
        i = j
    out = np.empty((len(boxes), 6), dtype=np.int64)
    for k in range(len(boxes)):
        for c in range(6):
            out[k, c] = boxes[k][c]
    return np.array(junctions), out
