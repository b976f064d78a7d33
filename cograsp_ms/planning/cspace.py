"""Configuration-space masks on the lattice, shared across all pairs of a scenario.

- `object_free[t, y, x]`: the lifted object at that pose clears the walls (tables pass
  under it). Computed once per scenario.
- one mask per grasp candidate: the candidate's base, rigidly attached to the object as
  at the grasp, clears walls, tables and the map bounds. Computed once per candidate,
  then a pair's free space is just `object_free & mask_i & mask_j`.

A cell stands for its yaw interval: it is free if the body clears at the cell's yaw and
at the half-steps either side. Those half-step samples are shared by neighbouring cells,
so a mask costs two yaw samples per cell, not three. The object keeps `object_margin`
from the walls, a base `base_margin` from walls and tables. A distance field of the
obstacles decides most cells (from the object's bounding circle; from two covering and
two inscribed circles of the base footprint); only cells in the thin band between fall
back to the exact separating-axis test.

Masks do not depend on the table or the yaw a scenario starts at, only on the scene, the
object, the lattice, the margins and (for a base) its offset in the object frame; and the
candidates of one scene and object repeat the same few hundred offsets at every table and
yaw (they are sampled every 6 degrees about each handle in the world frame, and the paper's
yaw grids are multiples of that). `FormationSpace.shared` keeps a space per scene and
object in the process (and per fallback window: one per table), with its base masks, so a
dataset run builds each mask once rather than once per scenario.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import shapely

from cograsp_ms import robot_model
from cograsp_ms.planning.bounded import BoundedCache
from cograsp_ms.planning.collision import FIELD_RES, FIELD_SLACK, FIELD_UNDERSTATES, DistanceField, _separated, body_hits, field_at
from cograsp_ms.planning.convex_sets import ConvexSet
from cograsp_ms.planning.lattice import Lattice


@numba.njit(cache=True)
def _object_mask(xs, ys, sure, verts, counts, centres, radii, radius, ov, oc, ocent, orad, margin, field, fx0, fy0, fres, slack, out):
    """out[t, y, x] = 0 where the object, at the cell's yaw or a half-step either side,
    comes within `margin` of a wall; cells the field shows `sure` are free at every yaw."""
    nt = out.shape[0]
    moved = np.empty((verts.shape[1], 2))
    for u in range(2 * nt):
        t1, t2 = u // 2, (u + 1) // 2 % nt
        yaw = -math.pi + u * math.pi / nt
        for iy in range(ys.shape[0]):
            for ix in range(xs.shape[0]):
                if sure[iy, ix] or not (out[t1, iy, ix] or out[t2, iy, ix]):
                    continue
                if body_hits(
                    verts, counts, centres, radii, radius, xs[ix], ys[iy], yaw, ov, oc, ocent, orad, margin, field, fx0, fy0, fres, slack, moved
                ):
                    out[t1, iy, ix] = out[t2, iy, ix] = 0


@numba.njit(cache=True)
def _base_mask(xs, ys, rx, ry, phi, field, fx0, fy0, fres, a_out, r_out, b_in, r_in, slack, under, rect, ov, oc, ocent, orad, margin, out):
    """out[t, y, x] (the object's mask on entry) = 0 where the attached base, at the
    cell's yaw or a half-step either side, comes within `margin` of an obstacle."""
    nt = out.shape[0]
    for u in range(2 * nt):
        _base_mask_at(
            u // 2,
            (u + 1) // 2 % nt,
            -math.pi + u * math.pi / nt,
            xs,
            ys,
            rx,
            ry,
            phi,
            field,
            fx0,
            fy0,
            fres,
            a_out,
            r_out,
            b_in,
            r_in,
            slack,
            under,
            rect,
            ov,
            oc,
            ocent,
            orad,
            margin,
            out,
        )


@numba.njit(cache=True)
def _base_mask_at(
    t1, t2, yaw, xs, ys, rx, ry, phi, field, fx0, fy0, fres, a_out, r_out, b_in, r_in, slack, under, rect, ov, oc, ocent, orad, margin, out
):
    """One yaw sample, shared by cells t1 and t2 (the same cell at its centre yaw)."""
    moved = np.empty((4, 2))
    c, s = np.cos(yaw), np.sin(yaw)
    psi = yaw + phi
    cp, sp = np.cos(psi), np.sin(psi)
    ox, oy = c * rx - s * ry, s * rx + c * ry
    clear, hit = r_out + margin + slack, r_in - under
    step = xs[1] - xs[0] if xs.shape[0] > 1 else 1.0
    for iy in range(ys.shape[0]):
        # the field is 1-Lipschitz: a cell far inside the clear (blocked) range settles the
        # next cells along the row, as far as one step each uses up of the excess
        clear_to, blocked_to = -1, -1
        for ix in range(xs.shape[0]):
            if ix <= blocked_to:
                out[t1, iy, ix] = out[t2, iy, ix] = 0
                continue
            if ix <= clear_to or not (out[t1, iy, ix] or out[t2, iy, ix]):
                continue
            X, Y = xs[ix] + ox, ys[iy] + oy
            d_out = min(
                field_at(field, fx0, fy0, fres, X + a_out * cp, Y + a_out * sp), field_at(field, fx0, fy0, fres, X - a_out * cp, Y - a_out * sp)
            )
            if d_out > clear:
                clear_to = ix + int(math.ceil((d_out - clear) / step)) - 1
                continue
            d_in = min(field_at(field, fx0, fy0, fres, X + b_in * cp, Y + b_in * sp), field_at(field, fx0, fy0, fres, X - b_in * cp, Y - b_in * sp))
            if d_in < hit:
                out[t1, iy, ix] = out[t2, iy, ix] = 0
                blocked_to = ix + int(math.ceil((hit - d_in) / step)) - 1
                continue
            for v in range(4):
                moved[v, 0] = X + cp * rect[v, 0] - sp * rect[v, 1]
                moved[v, 1] = Y + sp * rect[v, 0] + cp * rect[v, 1]
            for o in range(ov.shape[0]):
                dx, dy = X - ocent[o, 0], Y - ocent[o, 1]
                reach = r_out + a_out + orad[o] + margin
                if dx * dx + dy * dy > reach * reach:
                    continue
                if not _separated(moved, 4, ov[o], oc[o], margin):
                    out[t1, iy, ix] = out[t2, iy, ix] = 0
                    break


OFFSET_DECIMALS = 9
"""Base offsets are rounded to the nanometre (and nano-radian) before a mask is built, so
offsets that differ only by floating-point noise (the same candidate at another yaw) give
one mask, whichever scenario builds it first."""
SHARED_SPACES = 4
"""Shared spaces a process keeps: a scene and object's, and its fallback lattices'."""
SHARED_MASK_BYTES = 448 << 20
"""Memory the base masks of all shared spaces of a process may take, and the sweep masks of
tight scenes (`memoised`), packed 8 to a byte (a training scene's mask packs to 0.2 MB, a
fallback lattice's to about 1.5 MB, a candidate's sweeps there to 3 MB); the least recently
used go first. With the other budgets and the search's arrays, a labelling process stays
under 3 GB on the tight scenes."""


SHARED_DERIVED_BYTES = 1 << 28
"""Memory the fields derived from shared masks (the search heuristics: a planar one per
candidate, 60 kB on a training lattice) may take in a process."""


_shared_spaces = BoundedCache(SHARED_SPACES, lambda space: 1)
_shared_masks = BoundedCache(SHARED_MASK_BYTES)
_shared_derived = BoundedCache(SHARED_DERIVED_BYTES)


def offset_key(offset) -> tuple[float, float, float]:
    """A base offset rounded to OFFSET_DECIMALS: what the masks of an offset are keyed by."""
    return tuple(round(float(v), OFFSET_DECIMALS) for v in offset)


def refined(coarse: np.ndarray, shape: tuple[int, int, int], factor: int) -> np.ndarray:
    """A (T, Y, X) mask carried over to the lattice `factor` times finer (Lattice.covering
    of the same bounds): a fine cell is free where the coarse cells on either side of it
    along each axis all are (yaw wraps, the map's edge clamps)."""
    out = coarse
    for axis, n in enumerate(shape):
        k = np.arange(n)
        if axis == 0:  # fine yaw t sits at coarse t / factor
            pos, size = k / factor, coarse.shape[0]
            lo, hi = np.floor(pos).astype(int) % size, np.ceil(pos).astype(int) % size
        else:  # fine node k at (k + 1) / factor - 1 coarse steps from the first coarse node
            pos, size = (k + 1) / factor - 1, coarse.shape[axis]
            lo, hi = np.clip(np.floor(pos), 0, size - 1).astype(int), np.clip(np.ceil(pos), 0, size - 1).astype(int)
        out = np.take(out, lo, axis=axis) & np.take(out, hi, axis=axis)
    return out


class FormationSpace:
    """Lattice masks of a scenario: the object's, and one per attached base offset.

    A fallback lattice refines only part of the map: given the `coarser` space, its masks
    are computed within `window` (planar slices) and carried over from the coarser ones
    elsewhere; bodies, obstacles and distance fields are the coarser space's. A shared
    space (`shared`) memoises its base masks."""

    def __init__(self, scenario, lattice: Lattice, object_margin: float, base_margin: float, coarser=None, window=None):
        self.scenario, self.lattice, self.coarser = scenario, lattice, coarser
        self.object_margin, self.base_margin = object_margin, base_margin
        self.window = (slice(None), slice(None)) if window is None else window
        self.key = None
        """Set on a shared space: what its masks depend on (scene, object, lattices, margins, window)."""
        if coarser is None:
            walls, bounds = scenario.walls, scenario.scene.bounds
            # the bodies and obstacles, as convex pieces (the planner's dense check uses them too)
            self.object_body = ConvexSet.from_polygons(scenario.carried_pieces())
            self.object_obstacles = ConvexSet.from_polygons(scenario.scene.wall_shapes)
            self.base_body = ConvexSet.from_polygons([robot_model.footprint_polygon((0.0, 0.0, 0.0))])
            self.base_obstacles = ConvexSet.from_polygons(scenario.scene.wall_shapes + [t.shape for t in scenario.scene.tables])
            self.object_field = DistanceField.of(walls, bounds)
            self.base_field = DistanceField.of(shapely.union(walls, scenario.tables), bounds)
        else:
            for name in ("object_body", "object_obstacles", "base_body", "base_obstacles", "object_field", "base_field"):
                setattr(self, name, getattr(coarser, name))
        self.object_free = self._object_mask(None if coarser is None else self.refined(coarser.object_free))
        half_l, half_w = robot_model.FOOTPRINT[0] / 2, robot_model.FOOTPRINT[1] / 2
        self._rect = robot_model.FOOTPRINT_CORNERS
        # two circles covering the footprint, two inscribed in it
        self._a_out, self._r_out = half_l / 2, math.hypot(half_l / 2, half_w)
        self._b_in, self._r_in = half_l - half_w, half_w

    @classmethod
    def shared(cls, scenario, lattice: Lattice, object_margin: float, base_margin: float, coarser=None, window=None) -> FormationSpace:
        """The space of the scenario's scene and object on this lattice (a fallback one:
        with its shared `coarser` space and `window`), one per process; its base masks
        memoised across the scenarios that share it."""
        planar = None if window is None else tuple((w.start, w.stop) for w in window)
        key = (scenario.scene, scenario.obj, lattice, object_margin, base_margin, None if coarser is None else coarser.key, planar)
        space = _shared_spaces.get(key)
        if space is None:
            space = cls(scenario, lattice, object_margin, base_margin, coarser, window)
            space.key = key
            _shared_spaces.put(key, space)
        return space

    def refined(self, coarse: np.ndarray) -> np.ndarray:
        """A mask of the coarser space carried over to this lattice."""
        return refined(coarse, self.lattice.shape, self.lattice.n_yaw // self.coarser.lattice.n_yaw)

    def _object_mask(self, outside) -> np.ndarray:
        lat, body, walls, f = self.lattice, self.object_body, self.object_obstacles, self.object_field
        wy, wx = self.window
        xs, ys = lat.xs()[wx], lat.ys()[wy]
        gx, gy = np.meshgrid(xs, ys)
        sure = f.at(gx, gy) > body.radius + self.object_margin + FIELD_SLACK
        free = np.ones(lat.shape, dtype=np.uint8) if outside is None else outside.copy()
        free[:, wy, wx] = 1
        _object_mask(
            xs,
            ys,
            sure,
            body.vertices,
            body.counts,
            body.centres,
            body.radii,
            body.radius,
            walls.vertices,
            walls.counts,
            walls.centres,
            walls.radii,
            self.object_margin,
            f.values,
            f.x0,
            f.y0,
            FIELD_RES,
            FIELD_SLACK,
            free[:, wy, wx],
        )
        return free

    def base_mask(self, offset) -> np.ndarray:
        """Mask of object poses at which a base attached at `offset` = (x, y, yaw) in the
        object frame is clear (and the object too)."""
        offset = offset_key(offset)
        return self.memoised(offset, lambda: self._base_mask(offset))

    def memoised(self, key, compute, layers: int | None = None) -> np.ndarray:
        """`compute()`, a mask of this space (T, Y, X), or a stack of `layers` of them, named
        by `key`: on a shared space kept packed 8 to a byte with the base masks (one budget,
        SHARED_MASK_BYTES), so the scenarios of a scene and object compute it once."""
        if self.key is None:
            return compute()
        packed = _shared_masks.get((self.key, key))
        if packed is not None:
            shape = self.lattice.shape if layers is None else (layers, *self.lattice.shape)
            return np.unpackbits(packed, count=math.prod(shape)).reshape(shape)
        mask = compute()
        _shared_masks.put((self.key, key), np.packbits(mask, axis=None))
        return mask

    def derived(self, key, compute) -> np.ndarray:
        """`compute()`, an array derived from this space's masks (a heuristic field), named by
        `key` (what it depends on beyond the space): on a shared space memoised with the
        masks, so the scenarios of a scene and object compute it once."""
        if self.key is None:
            return compute()
        value = _shared_derived.get((self.key, key))
        if value is None:
            value = compute()
            _shared_derived.put((self.key, key), value)
        return value

    def base_mask_within(self, offset, within: np.ndarray) -> np.ndarray:
        """base_mask(offset) & within, tested only at the cells free in `within` (a swing's
        mid-way footprints, where both its ends are free: a fraction of the cells); not
        memoised."""
        return self._base_mask(offset_key(offset), within)

    def _base_mask(self, offset: tuple[float, float, float], within: np.ndarray | None = None) -> np.ndarray:
        lat, obs, f = self.lattice, self.base_obstacles, self.base_field
        wy, wx = self.window
        out = self.object_free.copy() if self.coarser is None else self.refined(self.coarser.base_mask(offset)) & self.object_free
        out[:, wy, wx] = self.object_free[:, wy, wx]
        if within is not None:
            out &= within
        _base_mask(
            lat.xs()[wx],
            lat.ys()[wy],
            offset[0],
            offset[1],
            offset[2],
            f.values,
            f.x0,
            f.y0,
            FIELD_RES,
            self._a_out,
            self._r_out,
            self._b_in,
            self._r_in,
            FIELD_SLACK,
            FIELD_UNDERSTATES,
            self._rect,
            obs.vertices,
            obs.counts,
            obs.centres,
            obs.radii,
            self.base_margin,
            out[:, wy, wx],
        )
        return out
