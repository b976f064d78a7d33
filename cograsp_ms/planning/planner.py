"""The transport planner: a grasp pair in, a verified Bezier trajectory (or a reason) out.

Algorithm (why it is fast enough to label every pair of a scenario):

1. One SE(2) lattice per scenario (about 15k planar cells x 48-96 yaws, lattice.py). The object's
   free mask (lifted object vs walls) is computed once; each grasp candidate gets one
   mask of the object poses at which its base, attached as at the grasp, clears walls
   and tables (cspace.py). A pair's free space is the AND of three masks: nothing is
   recomputed per pair.
2. Statics: two friction grasps on vertical handles hold the object only if its centre
   of mass lies near the line through them (statics.py); other pairs are infeasible
   whatever the path. Single-robot pruning: a pair can only be feasible if each of its candidates alone,
   attached to the object, can reach the goal. Those m searches are shared by all m^2
   pairs; most infeasible pairs stop here.
3. For the rest, compiled A* over the AND-ed masks from the start pose to the goal disc,
   first on a 2x coarser lattice whose cells are free if any of their eight fine cells
   is (optimistic, so "no coarse path" proves "no fine path" and ends most infeasible
   pairs at an eighth of the cost), then on the fine lattice.
4. Convex regions seeded automatically along the path (regions.py): free axis-aligned
   boxes in (x, y, yaw). Cubic Bezier segments, four control points each, inside their
   boxes, C1 at the joints and at rest at both ends (bezier.py).
5. Dense exact verification: samples at most 1 cm / 1 degree apart, exact polygons
   (the object's convex pieces and both footprints against walls, tables and the map
   bounds, compiled separating-axis test with zero margin) and the reach annulus. A path
   that fails is re-smoothed less; a pair is feasible only with a trajectory that
   passes (the last resort is the lattice path itself, one straight segment per cell
   step). If even that fails, the cells around the failing pose are blocked for this
   pair and the search runs again (lazy collision checking, a few rounds). `Plan.verify()` re-checks a plan independently with shapely (verify.py) and
   measures its clearance.

The formation is rigid (each base keeps its grasp-time pose relative to the object):
the reach annulus and the formation constraint hold by construction and the formation
term F of the paper's objective is zero. Pairs whose rigid search fails go to a
refinement that lets each base swing about its handle (refinement.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from cograsp_ms import robot_model
from cograsp_ms.candidates import Candidate
from cograsp_ms.planning.bezier import BezierPath, through_waypoints
from cograsp_ms.planning.collision import collides
from cograsp_ms.planning.cspace import FormationSpace
from cograsp_ms.planning.formation import compose, relative_pose, transform_points
from cograsp_ms.planning.lattice import Lattice
from cograsp_ms.planning.regions import grow_boxes
from cograsp_ms.planning.search import astar
from cograsp_ms.planning.statics import can_hold
from cograsp_ms.planning.verify import MAX_STEP, MAX_TURN, Check, check_samples
from cograsp_ms.scenario import Scenario


@dataclass(frozen=True)
class PlannerConfig:
    planar_cells: int = 15000
    cell_budget: int = 2_200_000
    refine: int = 1
    """Lattice refinement factor (2 = twice the resolution in x, y and yaw)."""
    margin: float = 0.01
    """Clearance kept on the lattice (m)."""
    check_margin: float = 0.005
    """Clearance the dense check demands of every sample: room for tracking errors."""
    goal_radius: float = 0.10
    yaw_radius: float = 1.0
    """Metres of travel one radian of formation rotation costs in the search."""
    smoothing: tuple[float, ...] = (0.35, 0.15, 0.0)
    prune_singles: bool = True
    max_box_cells: int = 4000
    repairs: int = 3
    """Times a pair is searched again after its trajectory failed the dense check, with
    the lattice cells around the failing pose blocked (lazy collision checking)."""


FAST = PlannerConfig()
REFERENCE = PlannerConfig(refine=2, prune_singles=False)
"""Slow reference: twice the resolution, no pruning (every pair searched)."""


@dataclass
class Plan:
    """A verified transport of the object from its table to the goal."""

    pair: tuple[int, int]
    path: BezierPath
    offsets: np.ndarray  # (2, 3) bases in the object frame
    grasp_local: np.ndarray  # (2, 2) grasped handles in the object frame
    boxes: list = field(default_factory=list)  # convex regions (lo, hi) in (x, y, yaw)

    def sample(self, max_step: float = MAX_STEP, max_turn: float = MAX_TURN) -> np.ndarray:
        """Path parameters dense enough that no centre moves more than max_step and no yaw
        more than max_turn between samples."""
        radius = float(np.max(np.linalg.norm(self.offsets[:, :2], axis=1)))
        pieces = []
        for k, c in enumerate(self.path.control):
            d = np.diff(c, axis=0)
            speed = 3 * float(np.max(np.linalg.norm(d[:, :2], axis=1) + radius * np.abs(d[:, 2])))
            turn = 3 * float(np.max(np.abs(d[:, 2])))
            n = max(int(math.ceil(max(speed / max_step, turn / max_turn) * 1.05)), 1)
            pieces.append(k + np.arange(n) / n)
        pieces.append(np.array([float(self.path.segments)]))
        return np.concatenate(pieces)

    def poses(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Object frames (N, 3) and base poses (N, 2, 3) at path parameters s."""
        obj = self.path(s)
        return obj, np.stack([compose(obj, o) for o in self.offsets], axis=1)

    def verify(self, scenario: Scenario) -> Check:
        """Independent dense check (shapely) with the clearance measured."""
        obj, bases = self.poses(self.sample())
        return check_samples(scenario, obj, bases, self.grasp_local)


class TransportPlanner:
    """Plans pairs of one scenario's candidates; masks are built lazily and shared."""

    def __init__(self, scenario: Scenario, candidates: list[Candidate], config: PlannerConfig = FAST):
        self.scenario, self.candidates, self.config = scenario, candidates, config
        self.lattice = Lattice.covering(scenario.scene.bounds, config.planar_cells, config.cell_budget, config.refine)
        self.start = np.array(scenario.start_pose, dtype=float)
        self.offsets = [relative_pose(self.start, c.base_pose) for c in candidates]
        handles_local = np.array([h.position for h in scenario.obj.handles])
        self.grasp_local = [handles_local[c.handle] for c in candidates]
        self._masks: dict[int, np.ndarray] = {}
        self._coarse: dict[int | None, np.ndarray] = {}
        self._single: dict[int, bool] = {}

    @cached_property
    def space(self) -> FormationSpace:
        return FormationSpace(self.scenario, self.lattice, self.config.margin)

    def mask(self, i: int) -> np.ndarray:
        if i not in self._masks:
            self._masks[i] = self.space.base_mask(self.offsets[i])
        return self._masks[i]

    def coarse(self, i: int | None) -> np.ndarray:
        """Candidate i's mask (the object's for None) pooled over 2x2x2 blocks with "any"."""
        if i not in self._coarse:
            fine = self.space.object_free if i is None else self.mask(i)
            t, y, x = (n // 2 * 2 for n in fine.shape)
            self._coarse[i] = fine[:t, :y, :x].reshape(t // 2, 2, y // 2, 2, x // 2, 2).max(axis=(1, 3, 5))
        return self._coarse[i]

    def _coarse_path_exists(self, i: int, j: int, cell) -> bool:
        lat, goal = self.lattice, self.scenario.goal
        start = np.array([min(c // 2, n - 1) for c, n in zip(cell, self.coarse(None).shape)])
        slack = lat.step * math.sqrt(2) / 2
        path = astar(self.coarse(None), self.coarse(i), self.coarse(j), start, goal[0], goal[1], self.config.goal_radius + slack,
                     lat.x0 + lat.step / 2, lat.y0 + lat.step / 2, 2 * lat.step, 2 * lat.yaw_step, self.config.yaw_radius)  # fmt: skip
        return len(path) > 0

    # ------------------------------------------------------------------ search
    def _start_cell(self, masks) -> tuple[int, int, int] | None:
        """The free lattice cell nearest the start among its 8 surrounding corners."""
        lat, (x, y, yaw) = self.lattice, self.start
        fx, fy = (x - lat.x0) / lat.step, (y - lat.y0) / lat.step
        ft = (yaw + math.pi) / lat.yaw_step
        corners = []
        for ix in (math.floor(fx), math.ceil(fx)):
            for iy in (math.floor(fy), math.ceil(fy)):
                for t in (math.floor(ft), math.ceil(ft)):
                    if 0 <= ix < lat.nx and 0 <= iy < lat.ny:
                        corners.append(((ix - fx) ** 2 + (iy - fy) ** 2 + (t - ft) ** 2, (t % lat.n_yaw, iy, ix)))
        for _, cell in sorted(corners):
            if all(m[cell] for m in masks):
                return cell
        return None

    def _search(self, masks) -> np.ndarray:
        cell = self._start_cell(masks)
        if cell is None:
            return np.empty(0, dtype=np.int64)
        lat, goal = self.lattice, self.scenario.goal
        a, b, c = (masks + [masks[-1]] * 3)[:3]
        return astar(a, b, c, np.array(cell), goal[0], goal[1], self.config.goal_radius,
                     lat.x0, lat.y0, lat.step, lat.yaw_step, self.config.yaw_radius)  # fmt: skip

    def single_feasible(self, i: int) -> bool:
        """Can candidate i's base, attached alone to the object, carry it to the goal?"""
        if i not in self._single:
            self._single[i] = len(self._search([self.space.object_free, self.mask(i)])) > 0
        return self._single[i]

    def screen(self, i: int, j: int) -> str | None:
        """Reason the pair is infeasible without a search, or None."""
        ci, cj = self.candidates[i], self.candidates[j]
        if i == j or ci.handle == cj.handle:
            return "same_handle"
        if robot_model.footprint_polygon(ci.base_pose).intersects(robot_model.footprint_polygon(cj.base_pose)):
            return "bases_overlap"
        if not can_hold(self.scenario.obj, ci.handle, cj.handle):
            return "grasps_cannot_hold"
        if self.config.prune_singles and not (self.single_feasible(i) and self.single_feasible(j)):
            return "single_robot_blocked"
        return None

    # ------------------------------------------------------------------ plan
    def plan(self, i: int, j: int) -> tuple[Plan | None, str]:
        """A verified plan for the ordered pair (i, j), or None and the reason."""
        reason = self.screen(i, j)
        if reason is not None:
            return None, reason
        masks = [self.space.object_free, self.mask(i), self.mask(j)]
        cell = self._start_cell(masks)
        if cell is None or not self._coarse_path_exists(i, j, cell):
            return None, "no_path"
        reason = "no_path"
        for _ in range(self.config.repairs + 1):
            cells = self._search(masks)
            if len(cells) == 0:
                return None, reason
            plan, reason, where = self._trajectory((i, j), masks, cells)
            if plan is not None:
                return plan, reason
            # lazy collision checking: block the cells around the failing pose, search again
            if masks[2] is self.mask(j):
                masks[2] = masks[2].copy()
            self._block_around(masks[2], where)
        return None, reason

    def _block_around(self, mask: np.ndarray, config: np.ndarray) -> None:
        lat = self.lattice
        t, iy, ix = lat.nearest(*config)
        mask[[(t + d) % lat.n_yaw for d in (-1, 0, 1)], max(iy - 1, 0) : iy + 2, max(ix - 1, 0) : ix + 2] = 0

    def _trajectory(self, pair, masks, cells) -> tuple[Plan | None, str]:
        lat = self.lattice
        t_idx, rem = np.divmod(cells, lat.ny * lat.nx)
        y_idx, x_idx = np.divmod(rem, lat.nx)
        # unwrap yaw indices so the path turns continuously
        steps = (np.diff(t_idx) + lat.n_yaw // 2) % lat.n_yaw - lat.n_yaw // 2
        t_unwrapped = t_idx[0] + np.concatenate([[0], np.cumsum(steps)])
        junctions, boxes = grow_boxes(*masks, t_unwrapped, y_idx, x_idx, self.config.max_box_cells)
        origin = np.array([lat.x0, lat.y0, -math.pi])
        scale = np.array([lat.step, lat.step, lat.yaw_step])
        index = np.stack([x_idx, y_idx, t_unwrapped], axis=1).astype(float)
        waypoints = origin + index[junctions] * scale
        lo = origin + (np.stack([boxes[:, 4], boxes[:, 2], boxes[:, 0]], axis=1) - 0.5) * scale
        hi = origin + (np.stack([boxes[:, 5], boxes[:, 3], boxes[:, 1]], axis=1) + 0.5) * scale
        # start exactly at the object's pose on its table (yaw on the same branch)
        start = self.start.copy()
        start[2] = waypoints[0, 2] + (start[2] - waypoints[0, 2] + math.pi) % (2 * math.pi) - math.pi
        waypoints[0] = start
        lo[0], hi[0] = np.minimum(lo[0], start), np.maximum(hi[0], start)
        offsets = np.array([self.offsets[k] for k in pair])
        grasp_local = np.array([self.grasp_local[k] for k in pair])
        last = None
        for smoothing in self.config.smoothing:
            plan = Plan(pair, through_waypoints(waypoints, lo, hi, smoothing), offsets, grasp_local, list(zip(lo, hi)))
            last, where = self.dense_check(plan)
            if last is None:
                return plan, "ok", None
        # last resort: one straight segment per lattice step, each in its two cells' box
        cells = origin + index * scale
        cells[0] = start
        cell_lo = np.minimum(cells[:-1], cells[1:]) - 0.5 * scale
        cell_hi = np.maximum(cells[:-1], cells[1:]) + 0.5 * scale
        plan = Plan(pair, through_waypoints(cells, cell_lo, cell_hi, 0.0), offsets, grasp_local, list(zip(cell_lo, cell_hi)))
        last, where = self.dense_check(plan)
        if last is None:
            return plan, "ok", None
        return None, f"verify_{last}", where

    def dense_check(self, plan: Plan) -> tuple[str | None, np.ndarray | None]:
        """(None, None) if every dense sample is collision-free and within reach, else the
        reason and the object configuration of the first failing sample."""
        obj, bases = plan.poses(plan.sample())
        reach = np.linalg.norm(bases[:, :, :2] - transform_points(obj, plan.grasp_local), axis=2)
        bad = (reach.min(axis=1) < robot_model.REACH_MIN) | (reach.max(axis=1) > robot_model.REACH_MAX)
        if bad.any():
            return "reach", obj[np.argmax(bad)]
        space = self.space
        bad = collides(space.object_body, obj, space.object_obstacles, self.config.check_margin)
        if bad.any():
            return "object_wall", obj[np.argmax(bad)]
        (x0, y0), (x1, y1) = self.scenario.scene.bounds
        corners = space.base_body.vertices[0]
        for i in range(2):
            bad = collides(space.base_body, bases[:, i], space.base_obstacles, self.config.check_margin)
            if bad.any():
                return "base_obstacle", obj[np.argmax(bad)]
            world = transform_points(bases[:, i], corners)
            bad = (world[..., 0].min(1) < x0) | (world[..., 0].max(1) > x1) | (world[..., 1].min(1) < y0) | (world[..., 1].max(1) > y1)
            if bad.any():
                return "out_of_bounds", obj[np.argmax(bad)]
        return None, None
