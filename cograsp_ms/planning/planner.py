"""The transport planner: a grasp pair in, a verified Bezier trajectory (or a reason) out.

Algorithm (why it is fast enough to label every pair of a scenario):

1. One SE(2) lattice per scenario (about 15k planar cells x 48-96 yaws, lattice.py). The object's
   free mask (lifted object vs walls) is computed once; each grasp candidate gets one
   mask of the object poses at which its base, attached as at the grasp, clears walls
   and tables (cspace.py). A pair's free space is the AND of three masks: nothing is
   recomputed per pair.
2. Statics: two friction grasps on vertical handles hold the object only if its centre
   of mass lies near the line through them (statics.py); other pairs are infeasible
   whatever the path. Single-robot pruning: a pair can only be feasible if each of its
   candidates alone, attached to the object (swinging if it must), can reach the goal.
   Those m searches are shared by all m^2 pairs; most infeasible pairs stop here. A
   candidate that fails alone although the object alone gets through, and whose base
   starts closer to a wall or table than one lattice step, is tried again on a lattice
   twice as fine (built only when a scenario needs it: bases wedged between a table and
   a wall); if it passes there its pairs are planned on that lattice.
3. For the rest, compiled A* over the AND-ed masks from the start pose to the goal disc,
   first on a 2x coarser lattice whose cells are free if any of their eight fine cells
   is (optimistic, so "no coarse path" proves "no fine path" and ends most infeasible
   pairs at an eighth of the cost), then on the fine lattice.
4. Convex regions seeded automatically along the path (regions.py): free axis-aligned
   boxes in (x, y, yaw). Cubic Bezier segments, four control points each, inside their
   boxes, C1 at the joints and at rest at both ends (bezier.py).
5. Dense exact verification: samples at most 1 cm / 1 degree apart, exact polygons
   (the object's convex pieces and both footprints against walls, tables and the map
   bounds, compiled separating-axis test keeping `check_margin`) and the reach annulus.
   A path that fails is re-smoothed less; a pair is feasible only with a trajectory that
   passes (the last resort is the lattice path itself, one straight segment per cell
   step). If even that fails, the cells around the failing pose are blocked for this
   pair and the search runs again (lazy collision checking, a few rounds).
   `Plan.verify()` re-checks a plan independently with shapely (verify.py) and measures
   its clearance.

The fast path is a rigid formation (each base keeps its grasp-time pose relative to the
object): the reach annulus and the formation constraint hold by construction and the
formation term F of the paper's objective is zero. Pairs whose rigid search fails go to a
refinement that lets each base swing about its handle (swing.py): the same search over
(swing mode of base 0, swing mode of base 1, object cell), one mask per candidate and
mode, each swing costing `swing_weight` (the paper's w_F) times its arc, so the
formation flexes only where it must. The path then carries both swing angles as two more
Bezier coordinates and the dense check adds base against base.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
import shapely

from cograsp_ms import robot_model
from cograsp_ms.candidates import Candidate
from cograsp_ms.planning.bezier import through_waypoints
from cograsp_ms.planning.collision import collides
from cograsp_ms.planning.cspace import FormationSpace
from cograsp_ms.planning.formation import relative_pose, swung, transform_points
from cograsp_ms.planning.lattice import Lattice
from cograsp_ms.planning.plan import Plan
from cograsp_ms.planning.regions import grow_boxes
from cograsp_ms.planning.search import astar, decode
from cograsp_ms.planning.statics import can_hold
from cograsp_ms.planning.swing import compatible_modes, usable_modes
from cograsp_ms.provenance import provenance
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario

__all__ = ["FAST", "REFERENCE", "Plan", "PlannerConfig", "TransportPlanner"]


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
    swing_deg: tuple[float, ...] = (-30.0, 0.0, 30.0)
    """Swing modes of each base about its handle for the refinement; (0.0,) = rigid only."""
    swing_weight: float = 20.0
    """w_F: metres of travel that one metre of swing arc costs in the search."""
    fallback_refine: int = 2
    """A candidate that cannot carry the object alone on this lattice is tried again on
    one this many times finer (tight spots between tables and walls), and its pairs are
    then planned there; 1 = no fallback."""


FAST = PlannerConfig()
REFERENCE = PlannerConfig(refine=2, prune_singles=False, fallback_refine=1)
"""Slow reference: twice the resolution, no pruning (every pair searched)."""

_RIGID = np.ones((1, 1), dtype=np.uint8)


def _pooled(fine: np.ndarray) -> np.ndarray:
    """A mask (..., T, Y, X) pooled over 2x2x2 blocks with "any" (optimistic)."""
    t, y, x = (n // 2 * 2 for n in fine.shape[-3:])
    lead = fine.shape[:-3]
    blocks = fine[..., :t, :y, :x].reshape(*lead, t // 2, 2, y // 2, 2, x // 2, 2)
    return blocks.max(axis=(-5, -3, -1))


class TransportPlanner:
    """Plans pairs of one scenario's candidates; masks are built lazily and shared."""

    def __init__(self, scenario: Scenario, candidates: list[Candidate], config: PlannerConfig = FAST):
        self.scenario, self.candidates, self.config = scenario, candidates, config
        self.lattice = Lattice.covering(scenario.scene.bounds, config.planar_cells, config.cell_budget, config.refine)
        self.start = np.array(scenario.start_pose, dtype=float)
        self.offsets = [relative_pose(self.start, c.base_pose) for c in candidates]
        handles_local = np.array([h.position for h in scenario.obj.handles])
        self.grasp_local = [handles_local[c.handle] for c in candidates]
        self.betas = np.unique(np.deg2rad(np.append(config.swing_deg, 0.0)))
        self.unswung = int(np.flatnonzero(self.betas == 0.0)[0])
        self.swing_costs = config.swing_weight * robot_model.GRASP_RADIUS * np.diff(self.betas)
        self._masks: dict[int, np.ndarray] = {}
        self._modes: dict[int, np.ndarray] = {}
        self._coarse: dict = {}
        self._single: dict[int, bool] = {}
        self._fine_only: set[int] = set()

    @cached_property
    def provenance(self) -> dict:
        """What made this planner's plans: the scenario, the configuration, the code."""
        return provenance(self.scenario, self.config)

    @cached_property
    def space(self) -> FormationSpace:
        return FormationSpace(self.scenario, self.lattice, self.config.margin)

    @cached_property
    def fine(self) -> TransportPlanner:
        """The same planner on the fallback lattice, built on first need."""
        refine = self.config.refine * self.config.fallback_refine
        return TransportPlanner(self.scenario, self.candidates, replace(self.config, refine=refine, fallback_refine=1))

    @property
    def flexible(self) -> bool:
        return len(self.betas) > 1

    def mask(self, i: int) -> np.ndarray:
        """Object poses at which candidate i's unswung base (and the object) are clear."""
        if i not in self._masks:
            self._masks[i] = self.space.base_mask(self.offsets[i])
        return self._masks[i]

    def modes(self, i: int) -> np.ndarray:
        """(K, T, Y, X): candidate i's mask in each swing mode (zeros where unusable)."""
        if i not in self._modes:
            usable = usable_modes(self.scenario.carried_outline, self.offsets[i], self.grasp_local[i], self.betas)
            stack = np.zeros((len(self.betas), *self.lattice.shape), dtype=np.uint8)
            for k, beta in enumerate(self.betas):
                if k == self.unswung:
                    stack[k] = self.mask(i)
                elif usable[k]:
                    stack[k] = self.space.base_mask(swung(self.offsets[i], self.grasp_local[i], beta))
            self._modes[i] = stack
            self._masks[i] = stack[self.unswung]  # share the memory
        return self._modes[i]

    def _stack(self, i: int | None, flexible: bool) -> np.ndarray:
        if i is None:
            return self.space.object_free[None]
        return self.modes(i) if flexible else self.mask(i)[None]

    def _start_layer(self, stack: np.ndarray) -> int:
        """The unswung layer of a mask stack: every search starts there."""
        return self.unswung if len(stack) > 1 else 0

    def coarse(self, i: int | None, flexible: bool = False) -> np.ndarray:
        """Candidate i's mode stack (the object's for None) pooled with "any"."""
        key = (i, flexible and i is not None)
        if key not in self._coarse:
            self._coarse[key] = _pooled(self._stack(i, flexible))
        return self._coarse[key]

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

    def _search(self, free, stack_a, stack_b, allowed, cell, coarse: bool = False) -> np.ndarray:
        """A* states from `cell` with both bases unswung (fine lattice or its 2x pooling)."""
        lat, goal = self.lattice, self.scenario.goal
        k = 2 if coarse else 1
        start = [min(c // k, n - 1) for c, n in zip(cell, free.shape)]
        start += [self._start_layer(stack_a), self._start_layer(stack_b)]
        shift, radius = (lat.step / 2, self.config.goal_radius + lat.step * math.sqrt(2) / 2) if coarse else (0.0, self.config.goal_radius)
        return astar(free, stack_a, stack_b, allowed, self.swing_costs, self.swing_costs, np.array(start), goal[0], goal[1], radius,
                     lat.x0 + shift, lat.y0 + shift, k * lat.step, k * lat.yaw_step, self.config.yaw_radius)  # fmt: skip

    def single_feasible(self, i: int) -> bool:
        """Can candidate i's base, attached alone to the object (swinging if it must), carry
        it to the goal? A pair needs this of both its candidates. Nothing attached to the
        object gets through where the object alone cannot."""
        if i not in self._single:
            self._single[i] = self._object_reaches_goal and (self._alone_reaches_goal(i) or self._feasible_on_fine_lattice(i))
        return self._single[i]

    def _alone_reaches_goal(self, i: int) -> bool:
        """Single-robot search on this lattice, rigid first, then swinging."""
        free = self.space.object_free
        for flexible in (False, True) if self.flexible else (False,):
            stack = self._stack(i, flexible)
            cell = self._start_cell([free, stack[self._start_layer(stack)]])
            allowed = np.ones((len(stack), 1), dtype=np.uint8)
            if cell is not None and len(self._search(free, stack, free[None], allowed, cell)) > 0:
                return True
        return False

    def _feasible_on_fine_lattice(self, i: int) -> bool:
        """A candidate that fails alone is handed to the fallback lattice (with all its
        pairs) where that can help: its base starts closer to a wall or table than one
        lattice step, a gap this lattice cannot resolve, and it gets through there."""
        if self.config.fallback_refine <= 1:
            return False
        footprint = robot_model.footprint_polygon(self.candidates[i].base_pose)
        tight = footprint.distance(self._base_obstacles) < self.lattice.step
        if not (tight and self.fine.single_feasible(i)):
            return False
        self._fine_only.add(i)
        return True

    @cached_property
    def _object_reaches_goal(self) -> bool:
        free = self.space.object_free
        cell = self._start_cell([free])
        return cell is not None and len(self._search(free, free[None], free[None], _RIGID, cell)) > 0

    @cached_property
    def _base_obstacles(self):
        return shapely.union(self.scenario.walls, self.scenario.tables)

    def on_fine_lattice(self, i: int) -> bool:
        """Was candidate i (and so every pair with it) handed to the fallback lattice?"""
        return i in self._fine_only

    def screen(self, i: int, j: int) -> Reason | None:
        """Reason the pair is infeasible without a search, or None."""
        ci, cj = self.candidates[i], self.candidates[j]
        if i == j or ci.handle == cj.handle:
            return Reason.SAME_HANDLE
        if robot_model.footprint_polygon(ci.base_pose).intersects(robot_model.footprint_polygon(cj.base_pose)):
            return Reason.BASES_OVERLAP
        if not can_hold(self.scenario.obj, ci.handle, cj.handle):
            return Reason.GRASPS_CANNOT_HOLD
        if self.config.prune_singles and not (self.single_feasible(i) and self.single_feasible(j)):
            return Reason.SINGLE_ROBOT_BLOCKED
        return None

    # ------------------------------------------------------------------ plan
    def plan(self, i: int, j: int) -> tuple[Plan | None, Reason]:
        """A verified plan for the ordered pair (i, j), or None and the reason: OK for a
        rigid formation, OK_SWING for one the refinement had to flex."""
        reason = self.screen(i, j)
        if reason is not None:
            return None, reason
        if self._fine_only & {i, j}:
            return self.fine.plan(i, j)
        plan, reason = self._attempt(i, j, flexible=False)
        if plan is None and self.flexible:
            plan, reason = self._attempt(i, j, flexible=True)
            if plan is not None:
                reason = Reason.OK_SWING
        return plan, reason

    def _attempt(self, i: int, j: int, flexible: bool) -> tuple[Plan | None, Reason]:
        free, stack_a, stack_b = self.space.object_free, self._stack(i, flexible), self._stack(j, flexible)
        allowed = _RIGID
        if flexible:
            allowed = compatible_modes([self.offsets[i], self.offsets[j]], [self.grasp_local[i], self.grasp_local[j]], self.betas)
        cell = self._start_cell([free, stack_a[self._start_layer(stack_a)], stack_b[self._start_layer(stack_b)]])
        if cell is None:
            return None, Reason.NO_PATH
        coarse = self._search(self.coarse(None)[0], self.coarse(i, flexible), self.coarse(j, flexible), allowed, cell, coarse=True)
        if len(coarse) == 0:
            return None, Reason.NO_PATH
        reason, blocked = Reason.NO_PATH, False
        for _ in range(self.config.repairs + 1):
            states = self._search(free, stack_a, stack_b, allowed, cell)
            if len(states) == 0:
                return None, reason
            plan, reason, where = self._trajectory((i, j), (free, stack_a, stack_b), states)
            if plan is not None:
                return plan, reason
            # lazy collision checking: block the cells around the failing pose, search again
            if not blocked:
                stack_b, blocked = stack_b.copy(), True
            layer = int(np.argmin(np.abs(self.betas - where[4]))) if flexible else 0
            self._block_around(stack_b[layer], where)
        return None, reason

    def _block_around(self, mask: np.ndarray, config: np.ndarray) -> None:
        lat = self.lattice
        t, iy, ix = lat.nearest(*config[:3])
        mask[[(t + d) % lat.n_yaw for d in (-1, 0, 1)], max(iy - 1, 0) : iy + 2, max(ix - 1, 0) : ix + 2] = 0

    def _trajectory(self, pair, masks, states) -> tuple[Plan | None, Reason, np.ndarray | None]:
        """Bezier synthesis of a lattice path: convex boxes grown along each run of constant
        swing modes, a swing-in-place segment between runs, then the dense check."""
        lat, (free, stack_a, stack_b) = self.lattice, masks
        t_idx, y_idx, x_idx, mode_a, mode_b = decode(states, lat.shape, len(stack_b))
        betas_a = self.betas if len(stack_a) > 1 else np.zeros(1)
        betas_b = self.betas if len(stack_b) > 1 else np.zeros(1)
        # unwrap yaw indices so the path turns continuously
        steps = (np.diff(t_idx) + lat.n_yaw // 2) % lat.n_yaw - lat.n_yaw // 2
        t_unwrapped = t_idx[0] + np.concatenate([[0], np.cumsum(steps)])
        origin = np.array([lat.x0, lat.y0, -math.pi, 0.0, 0.0])
        scale = np.array([lat.step, lat.step, lat.yaw_step, 0.0, 0.0])
        half = np.array([0.5, 0.5, 0.5, 0.0, 0.0]) * scale
        configs = origin + np.stack([x_idx, y_idx, t_unwrapped, np.zeros_like(x_idx), np.zeros_like(x_idx)], axis=1) * scale
        configs[:, 3], configs[:, 4] = betas_a[mode_a], betas_b[mode_b]
        changes = np.flatnonzero((np.diff(mode_a) != 0) | (np.diff(mode_b) != 0)) + 1
        runs = zip(np.concatenate([[0], changes]), np.concatenate([changes, [len(states)]]))
        points, lo, hi = [], [], []
        for begin, end in runs:
            if points:  # swing in place from the previous run's last cell
                a, b = configs[begin - 1], configs[begin]
                lo.append(np.minimum(a, b) - half)
                hi.append(np.maximum(a, b) + half)
            junctions, boxes = grow_boxes(free, stack_a[mode_a[begin]], stack_b[mode_b[begin]], t_unwrapped[begin:end],
                                          y_idx[begin:end], x_idx[begin:end], self.config.max_box_cells)  # fmt: skip
            points.extend(begin + junctions)
            for t_lo, t_hi, y_lo, y_hi, x_lo, x_hi in boxes:
                corner_lo = origin + np.array([x_lo, y_lo, t_lo, 0, 0]) * scale - half
                corner_hi = origin + np.array([x_hi, y_hi, t_hi, 0, 0]) * scale + half
                corner_lo[3:] = corner_hi[3:] = configs[begin, 3:]
                lo.append(corner_lo)
                hi.append(corner_hi)
        waypoints, lo, hi = configs[points], np.array(lo), np.array(hi)
        # start exactly at the object's pose on its table (yaw on the same branch)
        start = np.concatenate([self.start, [0.0, 0.0]])
        start[2] = waypoints[0, 2] + (start[2] - waypoints[0, 2] + math.pi) % (2 * math.pi) - math.pi
        waypoints[0] = start
        lo[0], hi[0] = np.minimum(lo[0], start), np.maximum(hi[0], start)
        offsets = np.array([self.offsets[k] for k in pair])
        grasp_local = np.array([self.grasp_local[k] for k in pair])
        for smoothing in self.config.smoothing:
            plan = Plan(pair, through_waypoints(waypoints, lo, hi, smoothing), offsets, grasp_local, list(zip(lo, hi)), self.provenance)
            last, where = self.dense_check(plan)
            if last is None:
                return plan, Reason.OK, None
        # last resort: one straight segment per lattice step, each in its two cells' box
        configs[0] = start
        cell_lo = np.minimum(configs[:-1], configs[1:]) - half
        cell_hi = np.maximum(configs[:-1], configs[1:]) + half
        plan = Plan(pair, through_waypoints(configs, cell_lo, cell_hi, 0.0), offsets, grasp_local, list(zip(cell_lo, cell_hi)), self.provenance)
        last, where = self.dense_check(plan)
        if last is None:
            return plan, Reason.OK, None
        return None, last, where

    def dense_check(self, plan: Plan) -> tuple[Reason | None, np.ndarray | None]:
        """(None, None) if every dense sample is collision-free and within reach, else the
        reason and the configuration (object x, y, yaw, swings) of the first failing sample."""
        configs = plan.path(plan.sample())
        obj, bases = plan.placed(configs)
        reach = np.linalg.norm(bases[:, :, :2] - transform_points(obj, plan.grasp_local), axis=2)
        bad = (reach.min(axis=1) < robot_model.REACH_MIN) | (reach.max(axis=1) > robot_model.REACH_MAX)
        if bad.any():
            return Reason.REACH, configs[np.argmax(bad)]
        space = self.space
        bad = collides(space.object_body, obj, space.object_obstacles, self.config.check_margin)
        if bad.any():
            return Reason.OBJECT_WALL, configs[np.argmax(bad)]
        (x0, y0), (x1, y1) = self.scenario.scene.bounds
        corners = space.base_body.vertices[0]
        for i in range(2):
            for obstacles, reason in ((space.object_obstacles, Reason.BASE_WALL), (space.table_obstacles, Reason.BASE_TABLE)):
                bad = collides(space.base_body, bases[:, i], obstacles, self.config.check_margin)
                if bad.any():
                    return reason, configs[np.argmax(bad)]
            world = transform_points(bases[:, i], corners)
            bad = (world[..., 0].min(1) < x0) | (world[..., 0].max(1) > x1) | (world[..., 1].min(1) < y0) | (world[..., 1].max(1) > y1)
            if bad.any():
                return Reason.OUT_OF_BOUNDS, configs[np.argmax(bad)]
        if plan.swings:  # a rigid formation keeps its bases apart by construction
            other = relative_pose(bases[:, 0], bases[:, 1])
            bad = collides(space.base_body, other, space.base_body, self.config.check_margin)
            if bad.any():
                return Reason.BASE_BASE, configs[np.argmax(bad)]
        return None, None
