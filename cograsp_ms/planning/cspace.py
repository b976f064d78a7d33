"""Configuration-space masks on the lattice, shared across all pairs of a scenario.

- `object_free[t, y, x]`: the lifted object at that pose clears the walls (tables pass
  under it). Computed once per scenario.
- one mask per grasp candidate: the candidate's base, rigidly attached to the object as
  at the grasp, clears walls, tables and the map bounds. Computed once per candidate,
  then a pair's free space is just `object_free & mask_i & mask_j`.

Every test keeps a clearance `margin`. A distance field of the obstacles decides most
base cells from two covering and two inscribed circles of the footprint; only cells in
the thin band between fall back to the exact separating-axis test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import shapely
from scipy.ndimage import distance_transform_edt

from cograsp_ms import robot_model
from cograsp_ms.planning.collision import _separated, collides
from cograsp_ms.planning.convex_sets import ConvexSet
from cograsp_ms.planning.lattice import Lattice

FIELD_RES = 0.01
"""Resolution of the obstacle distance field (m); its error is covered by FIELD_SLACK."""
FIELD_SLACK = 0.015


@dataclass(frozen=True)
class DistanceField:
    values: np.ndarray  # (H, W) float64, metres to the nearest obstacle (0 inside / outside bounds)
    x0: float
    y0: float

    @classmethod
    def of(cls, obstacles, bounds) -> DistanceField:
        (bx0, by0), (bx1, by1) = bounds
        xs = np.arange(bx0 - FIELD_RES, bx1 + 2 * FIELD_RES, FIELD_RES)
        ys = np.arange(by0 - FIELD_RES, by1 + 2 * FIELD_RES, FIELD_RES)
        gx, gy = np.meshgrid(xs, ys)
        blocked = shapely.contains_xy(obstacles, gx, gy) | (gx < bx0) | (gx > bx1) | (gy < by0) | (gy > by1)
        return cls(distance_transform_edt(~blocked) * FIELD_RES, float(xs[0]), float(ys[0]))

    def at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        ix = np.clip(np.round((x - self.x0) / FIELD_RES).astype(int), 0, self.values.shape[1] - 1)
        iy = np.clip(np.round((y - self.y0) / FIELD_RES).astype(int), 0, self.values.shape[0] - 1)
        return self.values[iy, ix]


@numba.njit(cache=True)
def _base_mask(yaws, xs, ys, object_free, rx, ry, phi, field, fx0, fy0, fres,
               a_out, r_out, b_in, r_in, slack, rect, ov, oc, ocent, orad, margin, out):  # fmt: skip
    """out[t, y, x] = 1 where the attached base clears every obstacle at each of the
    yaws[t, :] (the cell's yaw and its half-steps either side)."""
    for t in range(yaws.shape[0]):
        for iy in range(ys.shape[0]):
            for ix in range(xs.shape[0]):
                out[t, iy, ix] = object_free[t, iy, ix]
        for k in range(yaws.shape[1]):
            _base_mask_at(t, yaws[t, k], xs, ys, rx, ry, phi, field, fx0, fy0, fres,
                          a_out, r_out, b_in, r_in, slack, rect, ov, oc, ocent, orad, margin, out)  # fmt: skip


@numba.njit(cache=True)
def _base_mask_at(t, yaw, xs, ys, rx, ry, phi, field, fx0, fy0, fres,
                  a_out, r_out, b_in, r_in, slack, rect, ov, oc, ocent, orad, margin, out):  # fmt: skip
    h, w = field.shape
    moved = np.empty((4, 2))
    c, s = np.cos(yaw), np.sin(yaw)
    psi = yaw + phi
    cp, sp = np.cos(psi), np.sin(psi)
    ox, oy = c * rx - s * ry, s * rx + c * ry
    for iy in range(ys.shape[0]):
        for ix in range(xs.shape[0]):
            if not out[t, iy, ix]:
                continue
            X, Y = xs[ix] + ox, ys[iy] + oy
            lo_out, lo_in = 1e9, 1e9
            for sign in (-1.0, 1.0):
                for off, is_out in ((a_out, True), (b_in, False)):
                    px, py = X + sign * off * cp, Y + sign * off * sp
                    jx = int(round((px - fx0) / fres))
                    jy = int(round((py - fy0) / fres))
                    d = field[jy, jx] if 0 <= jx < w and 0 <= jy < h else 0.0
                    if is_out:
                        lo_out = min(lo_out, d)
                    else:
                        lo_in = min(lo_in, d)
            if lo_out > r_out + margin + slack:
                continue
            if lo_in < r_in - slack:
                out[t, iy, ix] = 0
                continue
            for v in range(4):
                moved[v, 0] = X + cp * rect[v, 0] - sp * rect[v, 1]
                moved[v, 1] = Y + sp * rect[v, 0] + cp * rect[v, 1]
            free = True
            for o in range(ov.shape[0]):
                dx, dy = X - ocent[o, 0], Y - ocent[o, 1]
                reach = r_out + a_out + orad[o] + margin
                if dx * dx + dy * dy > reach * reach:
                    continue
                if not _separated(moved, 4, ov[o], oc[o], margin):
                    free = False
                    break
            if not free:
                out[t, iy, ix] = 0


class FormationSpace:
    """Lattice masks of a scenario: the object's, and one per attached base offset."""

    def __init__(self, scenario, lattice: Lattice, margin: float = 0.015, yaw_samples: int = 3):
        self.scenario, self.lattice, self.margin = scenario, lattice, margin
        # each cell stands for its yaw interval: test the centre and the half-steps either side
        half = np.linspace(-0.5, 0.5, yaw_samples) if yaw_samples > 1 else np.zeros(1)
        self.cell_yaws = lattice.yaws()[:, None] + half[None, :] * lattice.yaw_step
        bounds = scenario.scene.bounds
        walls = scenario.walls
        # the bodies and obstacles, as convex pieces (the planner's dense check uses them too)
        self.object_body = ConvexSet.from_polygons(scenario.carried_pieces())
        self.object_obstacles = ConvexSet.from_polygons(scenario.scene.wall_shapes)
        self.base_body = ConvexSet.from_polygons([robot_model.footprint_polygon((0.0, 0.0, 0.0))])
        self.table_obstacles = ConvexSet.from_polygons([t.shape for t in scenario.scene.tables])
        self.base_obstacles = ConvexSet.from_polygons(scenario.scene.wall_shapes + [t.shape for t in scenario.scene.tables])
        self.base_field = DistanceField.of(shapely.union(walls, scenario.tables), bounds)
        self.object_free = self._object_mask(DistanceField.of(walls, bounds))
        half_l, half_w = robot_model.FOOTPRINT[0] / 2, robot_model.FOOTPRINT[1] / 2
        self._rect = robot_model.FOOTPRINT_CORNERS
        # two circles covering the footprint, two inscribed in it
        self._a_out, self._r_out = half_l / 2, math.hypot(half_l / 2, half_w)
        self._b_in, self._r_in = half_l - half_w, half_w

    def _object_mask(self, field: DistanceField) -> np.ndarray:
        lat, body, walls = self.lattice, self.object_body, self.object_obstacles
        gx, gy = np.meshgrid(lat.xs(), lat.ys())
        clear = field.at(gx, gy)
        free = np.zeros(lat.shape, dtype=np.uint8)
        sure = clear > body.radius + self.margin + FIELD_SLACK
        unsure = ~sure & (clear > 0)
        for t, yaws in enumerate(self.cell_yaws):
            free[t][sure] = 1
            ok = np.ones(unsure.sum(), dtype=bool)
            for yaw in yaws:
                poses = np.stack([gx[unsure], gy[unsure], np.full(unsure.sum(), yaw)], axis=1)
                ok &= ~collides(body, poses, walls, self.margin)
            free[t][unsure] = ok
        return free

    def base_mask(self, offset) -> np.ndarray:
        """Mask of object poses at which a base attached at `offset` = (x, y, yaw) in the
        object frame is clear (and the object too)."""
        lat, obs, f = self.lattice, self.base_obstacles, self.base_field
        out = np.empty(lat.shape, dtype=np.uint8)
        _base_mask(self.cell_yaws, lat.xs(), lat.ys(), self.object_free, float(offset[0]), float(offset[1]), float(offset[2]),
                   f.values, f.x0, f.y0, FIELD_RES, self._a_out, self._r_out, self._b_in, self._r_in, FIELD_SLACK,
                   self._rect, obs.vertices, obs.counts, obs.centres, obs.radii, self.margin, out)  # fmt: skip
        return out
