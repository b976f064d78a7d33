"""Compiled separating-axis tests between posed convex bodies and static obstacles.

Used to build the lattice C-space masks, where millions of poses are tested; the
trajectory check in verify.py uses shapely instead, so the two stay independent.
"""

from __future__ import annotations

import numba
import numpy as np

from cograsp_ms.planning.convex_sets import ConvexSet


@numba.njit(cache=True)
def _separated(a, na, b, nb, margin):
    """True if convex polygons a and b (ccw) are more than `margin` apart along some
    edge normal of either (a conservative inflation of both by margin / 2)."""
    for poly, n, other, no in ((a, na, b, nb), (b, nb, a, na)):
        for i in range(n):
            j = (i + 1) % n
            ex = poly[j, 0] - poly[i, 0]
            ey = poly[j, 1] - poly[i, 1]
            length = np.sqrt(ex * ex + ey * ey)
            if length < 1e-12:
                continue
            nx = ey / length  # outward normal of a ccw edge
            ny = -ex / length
            base = poly[i, 0] * nx + poly[i, 1] * ny
            lowest = 1e18
            for k in range(no):
                d = other[k, 0] * nx + other[k, 1] * ny - base
                if d < lowest:
                    lowest = d
            if lowest > margin:
                return True
    return False


@numba.njit(cache=True, parallel=False)
def _collide(verts, counts, centres, radii, poses, ov, oc, ocent, orad, margin, out):
    n_pieces = verts.shape[0]
    k = verts.shape[1]
    moved = np.empty((k, 2))
    for p in range(poses.shape[0]):
        x, y, yaw = poses[p, 0], poses[p, 1], poses[p, 2]
        c, s = np.cos(yaw), np.sin(yaw)
        hit = False
        for q in range(n_pieces):
            cx = x + c * centres[q, 0] - s * centres[q, 1]
            cy = y + s * centres[q, 0] + c * centres[q, 1]
            transformed = False
            for o in range(ov.shape[0]):
                dx = cx - ocent[o, 0]
                dy = cy - ocent[o, 1]
                reach = radii[q] + orad[o] + margin
                if dx * dx + dy * dy > reach * reach:
                    continue
                if not transformed:
                    for v in range(k):
                        moved[v, 0] = x + c * verts[q, v, 0] - s * verts[q, v, 1]
                        moved[v, 1] = y + s * verts[q, v, 0] + c * verts[q, v, 1]
                    transformed = True
                if not _separated(moved, counts[q], ov[o], oc[o], margin):
                    hit = True
                    break
            if hit:
                break
        out[p] = hit


def collides(body: ConvexSet, poses: np.ndarray, obstacles: ConvexSet, margin: float = 0.0) -> np.ndarray:
    """Boolean (N,): does `body` placed at each (x, y, yaw) come within `margin` of an obstacle?"""
    poses = np.ascontiguousarray(poses, dtype=float).reshape(-1, 3)
    out = np.zeros(len(poses), dtype=np.bool_)
    if len(obstacles.counts) and len(body.counts):
        _collide(body.vertices, body.counts, body.centres, body.radii, poses,
                 obstacles.vertices, obstacles.counts, obstacles.centres, obstacles.radii, float(margin), out)  # fmt: skip
    return out
