"""Compiled separating-axis tests between posed convex bodies and static obstacles, with
an obstacle distance field that settles most poses without them.

Used to build the lattice C-space masks, where millions of poses are tested, and by the
planner's dense check of every trajectory; the independent check in verify.py uses
shapely instead, so the two stay independent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import shapely
from scipy.ndimage import distance_transform_edt

from cograsp_ms.planning.convex_sets import ConvexSet

FIELD_RES = 0.01
"""Resolution of the obstacle distance field (m)."""
FIELD_SLACK = 0.015
"""How far the field may overstate a distance (m): at most FIELD_RES * sqrt(2), because
pixels within FIELD_RES / sqrt(2) of an obstacle count as blocked (so obstacles thinner
than a pixel are not missed) and a query is rounded to the nearest pixel."""
FIELD_UNDERSTATES = FIELD_SLACK + FIELD_RES
"""How far it may understate one (m): the same, plus the whole pixels it is stored in."""


@dataclass(frozen=True)
class DistanceField:
    """Distance to the nearest obstacle, or to the map's edge, on a FIELD_RES grid, stored
    in whole pixels rounded down (uint8, saturating at 2.55 m): small enough to stay in a
    core's cache while the masks sweep it hundreds of times."""

    values: np.ndarray  # (H, W) uint8
    x0: float
    y0: float

    @classmethod
    def of(cls, obstacles, bounds) -> DistanceField:
        (bx0, by0), (bx1, by1) = bounds
        xs = np.arange(bx0 - FIELD_RES, bx1 + 2 * FIELD_RES, FIELD_RES)
        ys = np.arange(by0 - FIELD_RES, by1 + 2 * FIELD_RES, FIELD_RES)
        gx, gy = np.meshgrid(xs, ys)
        pad = FIELD_RES / math.sqrt(2) + 1e-9
        blocked = (gx < bx0 + pad) | (gx > bx1 - pad) | (gy < by0 + pad) | (gy > by1 - pad)
        if not obstacles.is_empty:
            blocked |= shapely.contains_xy(obstacles.buffer(pad, quad_segs=2), gx, gy)
        pixels = np.minimum(np.floor(distance_transform_edt(~blocked)), 255).astype(np.uint8)
        return cls(pixels, float(xs[0]), float(ys[0]))

    def at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        ix = np.clip(np.round((x - self.x0) / FIELD_RES).astype(int), 0, self.values.shape[1] - 1)
        iy = np.clip(np.round((y - self.y0) / FIELD_RES).astype(int), 0, self.values.shape[0] - 1)
        return self.values[iy, ix] * FIELD_RES


_NO_FIELD = DistanceField(np.zeros((1, 1), dtype=np.uint8), 0.0, 0.0)
"""A field that settles nothing: every pose gets the exact test."""


@numba.njit(cache=True)
def field_at(field, fx0, fy0, fres, x, y):
    """Distance field value at (x, y) in metres; 0 (blocked) off the field."""
    jx = int(round((x - fx0) / fres))
    jy = int(round((y - fy0) / fres))
    if 0 <= jx < field.shape[1] and 0 <= jy < field.shape[0]:
        return field[jy, jx] * fres
    return 0.0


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


@numba.njit(cache=True)
def body_hits(verts, counts, centres, radii, radius, x, y, yaw, ov, oc, ocent, orad, margin, field, fx0, fy0, fres, slack, moved):
    """Does the body (convex pieces) at pose (x, y, yaw) come within `margin` of an
    obstacle? A piece whose bounding circle the distance field shows clear is settled
    without testing, and all of them at once when the field shows the circle about the
    pose's origin that encloses every piece clear; `moved` is scratch space (K, 2)."""
    if field_at(field, fx0, fy0, fres, x, y) > radius + margin + slack:
        return False
    c, s = np.cos(yaw), np.sin(yaw)
    for q in range(verts.shape[0]):
        cx = x + c * centres[q, 0] - s * centres[q, 1]
        cy = y + s * centres[q, 0] + c * centres[q, 1]
        if field_at(field, fx0, fy0, fres, cx, cy) > radii[q] + margin + slack:
            continue
        transformed = False
        for o in range(ov.shape[0]):
            dx = cx - ocent[o, 0]
            dy = cy - ocent[o, 1]
            reach = radii[q] + orad[o] + margin
            if dx * dx + dy * dy > reach * reach:
                continue
            if not transformed:
                for v in range(verts.shape[1]):
                    moved[v, 0] = x + c * verts[q, v, 0] - s * verts[q, v, 1]
                    moved[v, 1] = y + s * verts[q, v, 0] + c * verts[q, v, 1]
                transformed = True
            if not _separated(moved, counts[q], ov[o], oc[o], margin):
                return True
    return False


@numba.njit(cache=True)
def _collide(verts, counts, centres, radii, radius, poses, ov, oc, ocent, orad, margin, field, fx0, fy0, fres, slack, first_only, out):
    """Fills out[p] for each pose (up to the first hit if `first_only`); the first hit's index or -1."""
    moved = np.empty((verts.shape[1], 2))
    first = -1
    for p in range(poses.shape[0]):
        out[p] = body_hits(
            verts,
            counts,
            centres,
            radii,
            radius,
            poses[p, 0],
            poses[p, 1],
            poses[p, 2],
            ov,
            oc,
            ocent,
            orad,
            margin,
            field,
            fx0,
            fy0,
            fres,
            slack,
            moved,
        )
        if out[p] and first < 0:
            first = p
            if first_only:
                break
    return first


def _run(body: ConvexSet, poses: np.ndarray, obstacles: ConvexSet, margin: float, field: DistanceField | None, first_only: bool):
    poses = np.ascontiguousarray(poses, dtype=float).reshape(-1, 3)
    out = np.zeros(len(poses), dtype=np.bool_)
    f = _NO_FIELD if field is None else field
    first = -1
    if len(obstacles.counts) and len(body.counts):
        first = _collide(
            body.vertices,
            body.counts,
            body.centres,
            body.radii,
            body.radius,
            poses,
            obstacles.vertices,
            obstacles.counts,
            obstacles.centres,
            obstacles.radii,
            float(margin),
            f.values,
            f.x0,
            f.y0,
            FIELD_RES,
            FIELD_SLACK,
            first_only,
            out,
        )
    return out, first


def collides(body: ConvexSet, poses: np.ndarray, obstacles: ConvexSet, margin: float = 0.0, field: DistanceField | None = None) -> np.ndarray:
    """Boolean (N,): does `body` placed at each (x, y, yaw) come within `margin` of an
    obstacle? `field`, a distance field of (at least) these obstacles, lets most poses
    skip the exact test."""
    return _run(body, poses, obstacles, margin, field, False)[0]


def first_collision(body: ConvexSet, poses: np.ndarray, obstacles: ConvexSet, margin: float = 0.0, field: DistanceField | None = None) -> int | None:
    """Index of the first of `poses` at which `collides` is true, or None; stops there."""
    first = _run(body, poses, obstacles, margin, field, True)[1]
    return None if first < 0 else int(first)


@numba.njit(cache=True)
def _first_outside(poses, corners, x0, y0, x1, y1):
    for p in range(poses.shape[0]):
        c, s = np.cos(poses[p, 2]), np.sin(poses[p, 2])
        for k in range(corners.shape[0]):
            x = poses[p, 0] + c * corners[k, 0] - s * corners[k, 1]
            y = poses[p, 1] + s * corners[k, 0] + c * corners[k, 1]
            if x < x0 or x > x1 or y < y0 or y > y1:
                return p
    return -1


def first_outside(poses: np.ndarray, corners: np.ndarray, bounds) -> int | None:
    """Index of the first pose (x, y, yaw) at which a body with these corners (body frame)
    leaves the rectangle `bounds` ((x0, y0), (x1, y1)), or None."""
    (x0, y0), (x1, y1) = bounds
    first = _first_outside(np.ascontiguousarray(poses, dtype=float).reshape(-1, 3), np.ascontiguousarray(corners, dtype=float), x0, y0, x1, y1)
    return None if first < 0 else int(first)
