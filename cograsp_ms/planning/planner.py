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
   twice as fine near the start (`fine_start`: built only when a scenario needs it, its
   own masks only within FALLBACK_WINDOW of the start, this lattice's elsewhere: bases
   wedged between a table and a wall); if it passes there its pairs are planned on it. In
   a passage too narrow for the object to keep one lattice step of room on every side, a
   candidate that fails alone is tried again on the lattice twice as fine everywhere
   (`fine`): there a centimetre of the lattice's coarseness can decide.
3. For the rest, compiled A* over the AND-ed masks from the start pose to the goal disc,
   once a path is known to exist: first on a 2x coarser lattice whose cells are free if
   any of their eight fine cells is (optimistic, so "no coarse path" proves "no fine path"
   and ends most infeasible pairs at an eighth of the cost), then on the lattice itself,
   by a depth-first flood over the same states (search.reachable), which proves "no path"
   at a constant cost a state where A* orders every reachable state by cost; single
   robots, whose paths are never used, only get the flood. A*'s heuristic is the exact
   cost-to-go of relaxations computed once (the object alone; each base alone in the
   plane), so it heads for the door instead of flooding the room (search.py). The search
   leaves the exact start pose for the nearest lattice cell that the object and both
   bases reach in a straight, dense-checked move (bases start 2 cm from their table).
4. Convex regions seeded automatically along the path (regions.py): free axis-aligned
   boxes in (x, y, yaw). Cubic Bezier segments, four control points each, inside their
   boxes, C1 at the joints and at rest at both ends (bezier.py).
5. Dense exact verification: samples at most 1 cm / 1 degree apart, exact polygons
   (the object's convex pieces against the walls keeping `object_clearance`, both
   footprints against walls, tables and the map bounds keeping `base_clearance`; a
   compiled separating-axis test, which an obstacle distance field spares most samples)
   and the reach annulus. A path that fails is re-smoothed less; a pair is feasible only
   with a trajectory that passes (the last resort is the lattice path itself, one
   straight segment per cell step). If even that fails, the cells around the failing pose
   are blocked for this pair and the search runs again (lazy collision checking, a few
   rounds). `Plan.verify()` re-checks a plan independently with shapely (verify.py) and
   measures its clearance. The lattice masks keep each clearance plus `lattice_slack`.

The fast path is a rigid formation (each base keeps its grasp-time pose relative to the
object): the reach annulus and the formation constraint hold by construction and the
formation term F of the paper's objective is zero. Pairs whose rigid search fails go to a
refinement that lets each base swing about its handle (swing.py): the same search over
(swing mode of base 0, swing mode of base 1, object cell), one mask per candidate and
mode, each swing costing `swing_weight` (the paper's w_F) times its arc, so the
formation flexes only where it must. The path then carries both swing angles as two more
Bezier coordinates and the dense check adds base against base. Where the object's passage
is tight (`_tight_passage`), a pair's swing is a lattice move only where the base also
clears at footprints between its two modes (`sweep_samples`, `sweeps`): there most paths
that swung on their ends alone failed the dense check mid-swing and were searched again,
at seconds a search on the fallback lattice. Where swinging formations
squeeze through (a 0.9 m corridor with a turn), a centimetre decides: a pair that fails
here although each of its candidates gets through alone, one of them only by swinging (or
any pair that fails here, where the object's passage is narrow), is searched again on the
lattice twice as fine everywhere (`fine`).
"""

from __future__ import annotations

import itertools
import math
import weakref
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
import shapely
from scipy import ndimage

from cograsp_ms import robot_model
from cograsp_ms.candidates import Candidate
from cograsp_ms.planning.bezier import through_waypoints
from cograsp_ms.planning.bounded import BoundedCache
from cograsp_ms.planning.collision import collides, first_collision, first_outside
from cograsp_ms.planning.cspace import FormationSpace, offset_key
from cograsp_ms.planning.formation import compose, flexed, relative_pose, transform_points
from cograsp_ms.planning.lattice import Lattice
from cograsp_ms.planning.plan import Plan
from cograsp_ms.planning.regions import grow_boxes
from cograsp_ms.planning.search import NO_SWEEPS, Workspace, astar, cost_to_go, decode, reachable
from cograsp_ms.planning.statics import can_hold, can_hold_team
from cograsp_ms.planning.swing import RIGID, ModeChain, compatible_modes, usable_modes
from cograsp_ms.planning.verify import MAX_STEP, MAX_TURN
from cograsp_ms.provenance import provenance
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario

__all__ = ["FAST", "RADIAL", "REFERENCE", "Plan", "PlannerConfig", "TransportPlanner"]


@dataclass(frozen=True)
class PlannerConfig:
    planar_cells: int = 15000
    cell_budget: int = 2_200_000
    refine: int = 1
    """Lattice refinement factor (2 = twice the resolution in x, y and yaw)."""
    object_clearance: float = 0.005
    """Gap the dense check keeps between the carried object and the walls (m): room for
    the object's tracking error under the executor's closed loop, which
    benchmarks/tracking_error.py measures; it must stay above that error's tail."""
    base_clearance: float = 0.006
    """Gap the dense check keeps between each base and the walls, the tables and (when a
    base swings) the other base (m): room for the bases' tracking error with the closed
    loop on (the bases carry the object's correction), which benchmarks/tracking_error.py
    measures; it must stay above that error's maximum."""
    lattice_slack: float = 0.005
    """The lattice masks keep each clearance plus this (m): a cell is only tested at its
    centre, and a little extra there makes the paths through it pass the dense check."""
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
    """w_F: metres of travel that one metre of a base's motion on the object (a swing arc,
    a radial move) costs in the search."""
    radial_m: tuple[float, ...] = ()
    """Radial modes of each base (m along the line to its handle from the grasp's 0.55 m:
    negative in, positive out, within the reach annulus) for a second refinement, tried
    where the swing fails; () = none (the labels of the shipped datasets)."""
    fallback_refine: int = 2
    """A candidate that cannot carry the object alone on this lattice is tried again on
    one this many times finer (tight spots between tables and walls), and its pairs are
    then planned there; 1 = no fallback."""
    team_swing: bool = False
    """A team of three whose rigid formation fails is tried with two of its bases swinging
    and the third rigid, for each choice of the rigid one (the search flexes two robots);
    False: teams carry rigid (the shipped three-robot datasets' labels)."""
    sweep_samples: int = 5
    """Where the object's passage is tight (`_tight_passage`), a pair's base changes mode
    in place on the lattice only where it clears at this many footprints evenly spaced
    between the two modes too (every 5 degrees of a 30-degree swing), not only at both
    ends: the dense check tests the whole way, and there a path swinging into a wall or
    table fails it and is searched again; 0 = ends only."""


FAST = PlannerConfig()
RADIAL = replace(FAST, radial_m=(-0.12, 0.12))
"""FAST with the radial refinement: where a pair gets through neither rigid nor swinging, a
base may come in to 0.43 m from its handle or go out to 0.67 m on the way (`--radial`)."""
REFERENCE = PlannerConfig(refine=2, prune_singles=False, fallback_refine=1)
"""Slow reference: twice the resolution, no pruning (every pair searched)."""

_RIGID = np.ones((1, 1), dtype=np.uint8)
_FEASIBLE_BY_CHAIN = (Reason.OK, Reason.OK_SWING, Reason.OK_RADIAL)
_TEAM_FLEX_ORDERS = ((0, 1, 2), (0, 2, 1), (1, 2, 0))
"""A flexing team's robots in the order its searches take them: the two that flex first,
the rigid one last (robot 2, 1, then 0)."""
"""The reason a pair planned with each chain (rigid, swing, radial) is feasible for."""
PLANNER_MASK_BYTES = 512 << 20
"""Memory a planner's unpacked masks (candidates' mode stacks), its fallback planners'
included, may take; one evicted is unpacked again from the shared packed masks (cspace.py)
or rebuilt. A training lattice's stack is 4.5 MB (every candidate's fits), a fallback
lattice's 36 MB (about fourteen fit)."""
PLANNER_POOLED_BYTES = 256 << 20
"""Memory the 2x poolings of those stacks may take, apart: a pair's first test reads only
them (an eighth of a stack: a fallback lattice's every candidate's fit in a tight scene),
so the stacks are needed only by the pairs it lets through."""
FALLBACK_WINDOW = 1.5
"""The fallback lattice is finer for object positions within this of the start (m, in x
and y): where bases start wedged between tables and walls (a base may have to squeeze
along a wall for a metre before it is free)."""


def _pooled(fine: np.ndarray) -> np.ndarray:
    """A mask (..., T, Y, X) pooled over 2x2x2 blocks with "any" (optimistic)."""
    t, y, x = (n // 2 * 2 for n in fine.shape[-3:])
    out = fine[..., :t, :y, :x]
    for axis in (-3, -2, -1):
        even = [slice(None)] * out.ndim
        odd = list(even)
        even[axis], odd[axis] = slice(0, None, 2), slice(1, None, 2)
        out = np.maximum(out[tuple(even)], out[tuple(odd)])
    return out


class TransportPlanner:
    """Plans pairs of one scenario's candidates; masks are built lazily and shared."""

    def __init__(
        self,
        scenario: Scenario,
        candidates: list[Candidate],
        config: PlannerConfig = FAST,
        parent: TransportPlanner | None = None,
        window: tuple[slice, slice] | None = None,
    ):
        self.scenario, self.candidates, self.config = scenario, candidates, config
        self.parent, self.window = (None if parent is None else weakref.proxy(parent)), window
        """A fallback planner (`fine`, `fine_start`) knows the planner it stands in for; with
        a `window` (planar slices of cells) its masks are its own only there and carried
        over from the parent's elsewhere. The parent holds it (`fine`, `fine_start`) and it holds
        the parent by a weak reference: a cycle would keep a scenario's masks and search arrays
        (gigabytes on a fallback lattice) alive until the collector's next full pass."""
        self.lattice = Lattice.covering(scenario.scene.bounds, config.planar_cells, config.cell_budget, config.refine)
        self.start = np.array(scenario.start_pose, dtype=float)
        self.offsets = [relative_pose(self.start, c.base_pose) for c in candidates]
        handles_local = np.array([h.position for h in scenario.obj.handles])
        self.grasp_local = [handles_local[c.handle] for c in candidates]
        self.chains = [RIGID, ModeChain.swing(config.swing_deg)] + ([ModeChain.radial(config.radial_m)] if config.radial_m else [])
        """Mode chains by refinement (`chain` arguments below): 0 rigid, 1 swing, 2 radial
        (where configured); a chain of one mode does not refine."""
        swing = [1] if len(self.chains[1]) > 1 else []
        self.passes = [[0, *swing]] + ([[2]] if len(self.chains) > 2 and len(self.chains[2]) > 1 else [])
        self.step_costs = [chain.costs(config.swing_weight) for chain in self.chains]
        """Each chain's search cost of a step between neighbouring modes (none for the rigid one)."""
        """The chains a pair tries in turn, on this lattice and then on its fallbacks, before
        the next pass: rigid and swinging, then (where configured) radial. A pair feasible
        without the radial modes keeps its plan and reason with them."""
        self._unpacked = BoundedCache(PLANNER_MASK_BYTES) if parent is None else parent._unpacked
        self._pooled = BoundedCache(PLANNER_POOLED_BYTES) if parent is None else parent._pooled
        """Candidates' masks and mode stacks, unpacked, and (apart) their 2x poolings: one
        budget each for a planner and its fallbacks, their keys told apart by `_level`."""
        self._level = (config.refine, None if window is None else tuple((w.start, w.stop) for w in window))
        self._heuristics: dict = {}
        self._start_options: dict = {}
        self._single: dict[tuple[int, int], bool] = {}
        self._handed: dict[int, str] = {}
        """Candidates handed (with all their pairs) to a fallback planner: its attribute name."""
        self._flexes_alone: set[int] = set()
        self._team_statics: dict[tuple[int, ...], bool] = {}
        self._workspace = Workspace() if parent is None else parent._workspace
        """The search's per-state arrays, one set for a planner and its fallbacks (on a fallback
        lattice 0.8 GB: a search runs on one lattice at a time)."""

    @cached_property
    def provenance(self) -> dict:
        """What made this planner's plans: the scenario, the configuration, the code."""
        return provenance(self.scenario, self.config)

    @cached_property
    def space(self) -> FormationSpace:
        c = self.config
        margins = (c.object_clearance + c.lattice_slack, c.base_clearance + c.lattice_slack)
        coarser = None if self.window is None else self.parent.space
        return FormationSpace.shared(self.scenario, self.lattice, *margins, coarser, self.window)

    @cached_property
    def fine(self) -> TransportPlanner:
        """The same planner on the fallback lattice, built on first need (pairs that must
        swing through a passage this lattice cannot resolve)."""
        return self._fallback(None)

    @cached_property
    def fine_start(self) -> TransportPlanner:
        """The fallback lattice finer only within FALLBACK_WINDOW of the start, where bases
        start wedged; this planner's masks carried over elsewhere (an eighth of the masks'
        cost there)."""
        lat, (x, y, _) = self.fine.lattice, self.start
        ix = np.flatnonzero(np.abs(lat.xs() - x) <= FALLBACK_WINDOW)
        iy = np.flatnonzero(np.abs(lat.ys() - y) <= FALLBACK_WINDOW)
        return self._fallback((slice(iy[0], iy[-1] + 1), slice(ix[0], ix[-1] + 1)))

    def _fallback(self, window) -> TransportPlanner:
        refine = self.config.refine * self.config.fallback_refine
        return TransportPlanner(self.scenario, self.candidates, replace(self.config, refine=refine, fallback_refine=1), self, window)

    def mask(self, i: int) -> np.ndarray:
        """Object poses at which candidate i's unflexed base (and the object) are clear."""
        for f in range(1, len(self.chains)):
            stack = self._unpacked.get((self._level, "modes", i, f))
            if stack is not None:
                return stack[self.chains[f].rest]
        mask = self._unpacked.get((self._level, "mask", i))
        if mask is None:
            mask = self.space.base_mask(self.offsets[i])
            self._unpacked.put((self._level, "mask", i), mask)
        return mask

    def modes(self, i: int, chain: int) -> np.ndarray:
        """(K, T, Y, X): candidate i's mask in each mode of the chain (zeros where unusable)."""
        stack = self._unpacked.get((self._level, "modes", i, chain))
        if stack is None:
            modes = self.chains[chain]
            usable = usable_modes(self.scenario.carried_outline, self.offsets[i], self.grasp_local[i], modes)
            stack = np.zeros((len(modes), *self.lattice.shape), dtype=np.uint8)
            for k, (beta, rho) in enumerate(zip(modes.betas, modes.rhos)):
                if k == modes.rest:
                    stack[k] = self.mask(i)
                elif usable[k]:
                    stack[k] = self.space.base_mask(flexed(self.offsets[i], self.grasp_local[i], beta, rho))
            self._unpacked.pop((self._level, "mask", i))  # the stack holds it
            self._unpacked.put((self._level, "modes", i, chain), stack)
        return stack

    def sweeps(self, i: int, chain: int) -> np.ndarray:
        """(K - 1, T, Y, X): the object poses at which candidate i's base clears the whole
        move between the chain's modes k and k + 1 (both ends and `sweep_samples` footprints
        between). Kept packed with the shared space's masks (FormationSpace.memoised): one
        evicted here is unpacked again, not recomputed."""
        key = (self._level, "sweeps", i, chain)
        sweeps = self._unpacked.get(key)
        if sweeps is None:
            modes = self.chains[chain]
            what = ("sweeps", offset_key(self.offsets[i]), tuple(self.grasp_local[i]), modes.key(), self.config.sweep_samples)
            sweeps = self.space.memoised(what, lambda: self._swept(i, chain), len(modes) - 1)
            self._unpacked.put(key, sweeps)
        return sweeps

    def _swept(self, i: int, chain: int) -> np.ndarray:
        """`sweeps` computed: each footprint between two modes tested only where both ends
        and the footprints before it are free."""
        modes, stack = self.chains[chain], self.modes(i, chain)
        sweeps = stack[:-1] & stack[1:]
        n = self.config.sweep_samples
        for k in range(len(modes) - 1):
            for f in np.arange(1, n + 1) / (n + 1):
                if not sweeps[k].any():
                    break
                beta = modes.betas[k] + f * (modes.betas[k + 1] - modes.betas[k])
                rho = modes.rhos[k] + f * (modes.rhos[k + 1] - modes.rhos[k])
                sweeps[k] = self.space.base_mask_within(flexed(self.offsets[i], self.grasp_local[i], beta, rho), sweeps[k])
        return sweeps

    def _stack(self, i: int | None, chain: int, coarse: bool = False) -> np.ndarray:
        """Candidate i's stack of the chain's modes (one layer if rigid; the object's mask
        for None), on the lattice or its 2x pooling."""
        chain = chain if i is not None else 0
        if coarse:
            key = (self._level, i, chain)
            pooled = self._pooled.get(key)
            if pooled is None:
                pooled = _pooled(self._stack(i, chain))
                self._pooled.put(key, pooled)
            return pooled
        if i is None:
            return self.space.object_free[None]
        return self.modes(i, chain) if chain else self.mask(i)[None]

    def _plane_heuristic(self, i: int | None, chain: int, coarse: bool) -> np.ndarray:
        """(Y, X) relaxed cost-to-go (search.py): the planar distance to the goal through the
        cells where candidate i's stack (the object's for None) is free at some yaw and mode."""
        chain = chain if i is not None else 0
        key = (i, chain, coarse)
        if key not in self._heuristics:
            # named by what the stack depends on: the base's offset, and its handle and modes where it flexes
            modes = (tuple(self.grasp_local[i]), self.chains[chain].key()) if chain else None
            what = ("plane",) if i is None else ("plane", offset_key(self.offsets[i]), modes)
            field = self._cost_to_go(what, lambda: self._stack(i, chain, coarse).any(axis=(0, 1))[None], coarse)
            self._heuristics[key] = field[0]
        return self._heuristics[key]

    def _cell_heuristic(self, coarse: bool) -> np.ndarray:
        """(T, Y, X) relaxed cost-to-go: the object's alone through its free cells. A fallback
        planner runs few searches on an 8x larger lattice: it repeats the planar one."""
        key = ("cells", coarse)
        if key not in self._heuristics:
            free = self._stack(None, False, coarse)[0]
            if self.parent is not None:
                self._heuristics[key] = np.broadcast_to(self._plane_heuristic(None, False, coarse), free.shape)
            else:
                self._heuristics[key] = self._cost_to_go(("cells",), lambda: free, coarse)
        return self._heuristics[key]

    def _cost_to_go(self, what: tuple, mask, coarse: bool) -> np.ndarray:
        """search.cost_to_go through the cells of `mask()`, a mask of this planner's space
        named by `what`; memoised with the space (FormationSpace.derived) for this goal."""
        lat, goal, c, k = self.lattice, self.scenario.goal, self.config, 2 if coarse else 1
        shift, radius = (lat.step / 2, c.goal_radius + lat.step * math.sqrt(2) / 2) if coarse else (0.0, c.goal_radius)
        key = (*what, coarse, tuple(goal), c.goal_radius, c.yaw_radius)
        return self.space.derived(
            key, lambda: cost_to_go(mask(), goal[0], goal[1], radius, lat.x0 + shift, lat.y0 + shift, k * lat.step, k * lat.yaw_step, c.yaw_radius)
        )

    def _start_layer(self, stack: np.ndarray, chain: int) -> int:
        """The unflexed layer of a mask stack: every search starts there."""
        return self.chains[chain].rest if len(stack) > 1 else 0

    # ------------------------------------------------------------------ search
    @cached_property
    def _start_corners(self) -> list[tuple[int, int, int]]:
        """The lattice cells at the corners of the start pose's cell, nearest first."""
        lat, (x, y, yaw) = self.lattice, self.start
        fx, fy = (x - lat.x0) / lat.step, (y - lat.y0) / lat.step
        ft = (yaw + math.pi) / lat.yaw_step
        corners = []
        for ix in (math.floor(fx), math.ceil(fx)):
            for iy in (math.floor(fy), math.ceil(fy)):
                for t in (math.floor(ft), math.ceil(ft)):
                    if 0 <= ix < lat.nx and 0 <= iy < lat.ny:
                        corners.append(((ix - fx) ** 2 + (iy - fy) ** 2 + (t - ft) ** 2, (t % lat.n_yaw, iy, ix)))
        return [cell for _, cell in sorted(set(corners))]

    def _start_ok(self, i: int | None) -> list[bool]:
        """Per start corner: it is free in candidate i's unflexed mask (the object's for None)
        and the straight move from the exact start pose to it keeps the object and that base
        clear (dense check)."""
        if i not in self._start_options:
            lat, ok = self.lattice, []
            free = self.space.object_free if i is None else self.mask(i)
            for t, iy, ix in self._start_corners:
                if not free[t, iy, ix]:
                    ok.append(False)
                    continue
                end = np.array([lat.x0 + ix * lat.step, lat.y0 + iy * lat.step, -math.pi + t * lat.yaw_step])
                end[2] = self.start[2] + (end[2] - self.start[2] + math.pi) % (2 * math.pi) - math.pi
                move = end - self.start
                n = math.ceil(max((np.hypot(*move[:2]) + self._radius * abs(move[2])) / MAX_STEP, abs(move[2]) / MAX_TURN))
                obj = self.start + np.linspace(0.0, 1.0, n + 1)[:, None] * move
                bases = [] if i is None else [compose(obj, self.offsets[i])]
                ok.append(self._collision(obj, bases)[0] is None)
            self._start_options[i] = ok
        return self._start_options[i]

    @cached_property
    def _radius(self) -> float:
        """Farthest any point of the object or of a base gets from the object's centre."""
        corner = float(np.hypot(*robot_model.FOOTPRINT)) / 2
        return max([self.space.object_body.radius] + [float(np.hypot(*o[:2])) + corner for o in self.offsets])

    def _start_cell(self, ids: tuple[int, ...]) -> tuple[int, int, int] | None:
        """The start corner nearest the start that the object and the unflexed bases of
        `ids` are free at and reach from the start pose (every search starts there)."""
        options = [self._start_ok(None)] + [self._start_ok(i) for i in ids]
        for k, cell in enumerate(self._start_corners):
            if all(ok[k] for ok in options):
                return cell
        return None

    def _search_args(self, a: int | None, b: int | None, chain: int, allowed, cell, coarse: bool, stacks, costs: bool) -> tuple:
        """The arguments `astar` and `reachable` share, for candidates a and b (None: the
        object alone) from `cell` with both bases unflexed, on the lattice or its 2x pooling;
        `stacks` (a's, b's; either None) replace their masks; `costs`: for A* (the last item, the workspace's arrays: Workspace.next).
        Only a pair's search on the lattice itself tests whole swings (`sweeps`); the 2x
        pooling, the union of the modes and a single robot, relaxations of it, do not."""
        k = 2 if coarse else 1
        stack_a, stack_b = (None, None) if stacks is None else stacks
        stack_a = self._stack(a, chain, coarse) if stack_a is None else stack_a
        stack_b = self._stack(b, chain, coarse) if stack_b is None else stack_b
        sweeps = [NO_SWEEPS, NO_SWEEPS]
        if a is not None and b is not None and not coarse and len(stack_a) > 1 and self._checks_sweeps:
            sweeps = [self.sweeps(a, chain), self.sweeps(b, chain)]
        start = [min(c // k, n - 1) for c, n in zip(cell, stack_a.shape[1:])]
        start += [self._start_layer(stack_a, chain), self._start_layer(stack_b, chain)]
        h_plane = np.maximum(self._plane_heuristic(a, chain, coarse), self._plane_heuristic(b, chain, coarse))
        work = self._workspace.next(len(stack_a) * len(stack_b) * stack_a[0].size, costs)
        return stack_a, stack_b, allowed, *sweeps, np.array(start), self._cell_heuristic(coarse), h_plane, work

    def _search(self, a: int | None, b: int | None, chain: int, allowed, cell, stacks=None) -> np.ndarray:
        """A* states of a cheapest path (search.astar) on the lattice; empty if there is none.
        `stacks` as for `_flood`."""
        stack_a, stack_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane, work = self._search_args(a, b, chain, allowed, cell, False, stacks, True)
        lat, costs = self.lattice, self.step_costs[chain]
        return astar(
            stack_a,
            stack_b,
            allowed,
            costs,
            costs,
            sweep_a,
            sweep_b,
            start,
            h_cell,
            h_plane,
            lat.step,
            lat.yaw_step,
            self.config.yaw_radius,
            *work,
        )

    def _reaches(self, a: int | None, b: int | None, chain: int, allowed, cell, coarse: bool = False, stacks=None) -> bool:
        """Is there a path at all (search.reachable: the answer `_search` would give, without
        ordering the states by cost)? On the 2x pooling, no path proves none on the lattice.
        A flexing search floods the union of each robot's modes first (a cell free in any
        mode, mode changes free and any pair of modes allowed): every flexing path is a path
        there, so no path there proves none, over a ninth of the states (in tight scenes
        most swinging pairs end here). `stacks` as for `_flood`."""
        if chain and not self._flood(a, b, chain, _RIGID, cell, coarse, (self._union(a, chain, coarse), self._union(b, chain, coarse))):
            return False
        return self._flood(a, b, chain, allowed, cell, coarse, stacks)

    def _flood(self, a: int | None, b: int | None, chain: int, allowed, cell, coarse: bool, stacks=None) -> bool:
        """search.reachable for candidates a and b (`stacks` replacing their masks), with the
        heuristics of their stacks of the chain's modes."""
        *args, work = self._search_args(a, b, chain, allowed, cell, coarse, stacks, False)
        return reachable(*args, *work)

    def _union(self, i: int | None, chain: int, coarse: bool) -> np.ndarray:
        """(1, T, Y, X): candidate i's stack of the chain's modes free in any mode (the
        object's mask for None), kept beside the stacks it comes from (the 2x poolings or
        the masks): every pair with i floods it on both."""
        if i is None:
            return self._stack(None, 0, coarse)
        cache, key = (self._pooled if coarse else self._unpacked), (self._level, "union", i, chain, coarse)
        union = cache.get(key)
        if union is None:
            union = self._stack(i, chain, coarse).max(axis=0, keepdims=True)
            cache.put(key, union)
        return union

    def single_feasible(self, i: int) -> bool:
        """Can candidate i's base, attached alone to the object (flexing if it must), carry
        it to the goal? A pair needs this of both its candidates. Nothing attached to the
        object gets through where the object alone cannot."""
        return any(self._single_in_pass(i, p) for p in range(len(self.passes)))

    def _single_in_pass(self, i: int, p: int) -> bool:
        """single_feasible with the chains of pass p: on this lattice, else on a fallback."""
        if (i, p) not in self._single:
            self._single[i, p] = self._object_reaches_goal and (self._alone_reaches_goal(i, self.passes[p]) or self._feasible_on_fine_lattice(i, p))
        return self._single[i, p]

    def _alone_reaches_goal(self, i: int, chains: list[int]) -> bool:
        """Single-robot search on this lattice over the chains in turn, rigid first (a flexing
        success noted in `_flexes_alone`); each on the 2x pooling first (no path there proves
        none here, at an eighth of the cost). A fallback planner is never asked whether a
        candidate needs to flex, so it runs the flexing chains alone, which find every rigid
        way too: a candidate that cannot get through costs one exhaustive search a chain
        there, not two."""
        flexing = [chain for chain in chains if chain]
        for chain in chains if self.config.fallback_refine > 1 or not flexing else flexing:
            cell = self._start_cell((i,))
            allowed = np.ones((len(self._stack(i, chain)), 1), dtype=np.uint8)
            if cell is not None and self._reaches(i, None, chain, allowed, cell):
                if chain:
                    self._flexes_alone.add(i)
                return True
        return False

    def _feasible_on_fine_lattice(self, i: int, p: int) -> bool:
        """A candidate that fails alone in pass p is handed to a fallback lattice (with all
        its pairs) where that can help and it gets through there in that pass: `fine_start`
        if its base starts wedged (`_wedged`), `fine` if the object's passage is narrow
        (`_narrow`)."""
        if self._wedged(i) and self.fine_start._single_in_pass(i, p):
            self._handed[i] = "fine_start"
        elif self._narrow and self.fine._single_in_pass(i, p):
            self._handed[i] = "fine"
        return i in self._handed

    def _wedged(self, i: int) -> bool:
        """Does candidate i's base start closer to a wall or table than one lattice step, a
        gap this lattice cannot resolve (and is there a finer one to try)?"""
        if self.config.fallback_refine <= 1:
            return False
        return self._footprints[i].distance(self._base_obstacles) < self.lattice.step

    @cached_property
    def _narrow(self) -> bool:
        """Is the object's passage tight (`_tight_passage`), and is there a finer lattice to
        try? Then a candidate's failure alone may come from this lattice's coarseness."""
        return self.config.fallback_refine > 1 and self._tight_passage

    @cached_property
    def _checks_sweeps(self) -> bool:
        """Do this planner's pairs test their swings all the way (`sweep_samples`)?"""
        return self.config.sweep_samples > 0 and self._tight_passage

    @cached_property
    def _tight_passage(self) -> bool:
        """Does the object alone get to the goal only through cells with less than one
        lattice step of room to spare (its mask eroded by a cell in x and y leaves no way)?
        A property of the scenario, asked on the lattice of refinement 1 (a fallback asks
        the planner it stands in for; a finer planner, one on that lattice)."""
        if self.parent is not None:
            return self.parent._tight_passage
        if self.config.refine != 1:
            return TransportPlanner(self.scenario, [], replace(self.config, refine=1))._tight_passage
        free = self.space.object_free
        roomy = self.space.derived(("eroded",), lambda: ndimage.binary_erosion(free, np.ones((1, 3, 3), dtype=bool)).astype(np.uint8))
        to_go = self._cost_to_go(("roomy",), lambda: roomy, coarse=False)
        return not any(roomy[cell] and np.isfinite(to_go[cell]) for cell in self._start_corners)

    @cached_property
    def _object_reaches_goal(self) -> bool:
        cell = self._start_cell(())
        return cell is not None and self._reaches(None, None, False, _RIGID, cell)

    @cached_property
    def _footprints(self) -> list:
        """Each candidate's base footprint at the grasp (polygons)."""
        return [robot_model.footprint_polygon(c.base_pose) for c in self.candidates]

    @cached_property
    def _holds(self) -> np.ndarray:
        """(H, H) bool: the handle pairs whose two friction grasps can hold the object
        (statics.py; the diagonal is never asked)."""
        obj, n = self.scenario.obj, len(self.scenario.obj.handles)
        return np.array([[a != b and can_hold(obj, a, b) for b in range(n)] for a in range(n)])

    @cached_property
    def _overlaps(self) -> np.ndarray:
        """(m, m) bool: the candidates whose base footprints at the grasp intersect (every
        screen reads it: m^2 pairs, m^3 teams)."""
        feet = np.array(self._footprints, dtype=object)
        a, b = shapely.STRtree(feet).query(feet, predicate="intersects")
        out = np.zeros((len(feet), len(feet)), dtype=bool)
        out[a, b] = True
        return out

    def _team_holds(self, handles: tuple[int, ...]) -> bool:
        """statics.can_hold_team of sorted handles, memoised (a scenario asks each handle
        triple for every team of candidates on it)."""
        if handles not in self._team_statics:
            self._team_statics[handles] = can_hold_team(self.scenario.obj, handles)
        return self._team_statics[handles]

    @cached_property
    def _base_obstacles(self):
        return shapely.union(self.scenario.walls, self.scenario.tables)

    def flexes_alone(self, i: int) -> bool:
        """Does candidate i get through alone only by flexing (its pairs that fail here are
        tried on the finer lattice)?"""
        return self.config.fallback_refine > 1 and self.single_feasible(i) and i in self._flexes_alone

    def _fine_may_help(self, i: int) -> bool:
        """Is a pair with candidate i that fails here worth the lattice twice as fine: i gets
        through alone only by flexing, or the object's passage is narrow (`_narrow`)?"""
        return self.flexes_alone(i) or self._narrow

    def on_fine_lattice(self, i: int) -> bool:
        """Was candidate i (and so every pair with it) handed to a fallback lattice?"""
        return i in self._handed

    def screen(self, *ids: int) -> Reason | None:
        """Reason the pair (or the team of three) is infeasible without a search, or None."""
        handles = [self.candidates[k].handle for k in ids]
        if len(set(handles)) < len(ids):
            return Reason.SAME_HANDLE
        if any(self._overlaps[a, b] for a, b in itertools.combinations(ids, 2)):
            return Reason.BASES_OVERLAP
        if not (self._holds[handles[0], handles[1]] if len(ids) == 2 else self._team_holds(tuple(sorted(handles)))):
            return Reason.GRASPS_CANNOT_HOLD
        if self.config.prune_singles and not all(self.single_feasible(k) for k in ids):
            return Reason.SINGLE_ROBOT_BLOCKED
        return None

    # ------------------------------------------------------------------ plan
    def plan(self, *ids: int) -> tuple[Plan | None, Reason]:
        """A verified plan for the ordered pair (i, j) (robot k takes candidate ids[k]), or
        for a team of three, or None and the reason: OK for a rigid formation, OK_SWING or
        OK_RADIAL for a pair's that a refinement had to flex (a team's formation stays
        rigid)."""
        reason = self.screen(*ids)
        if reason is not None:
            return None, reason
        handed = {self._handed[k] for k in ids if k in self._handed}
        if handed:
            return getattr(self, "fine" if "fine" in handed else "fine_start").plan(*ids)
        first = None
        for chains in self.passes if len(ids) == 2 else self.passes[:1]:
            plan, reason = self._pass(ids, chains)
            if plan is not None:
                return plan, reason
            first = first or reason  # a pair failing every pass: the reason without the radial modes
        return None, first

    def _pass(self, ids: tuple[int, ...], chains: list[int]) -> tuple[Plan | None, Reason]:
        """The chains' attempts on this lattice, then on the fallbacks that may help."""
        plan, reason = self._attempts(ids, chains)
        for fallback, needed in ((self.fine_start, self._wedged), (self.fine, self._fine_may_help)):
            if plan is None and any(needed(k) for k in ids):
                fine_plan, fine_reason = fallback._attempts(ids, chains)
                if fine_plan is not None:
                    return fine_plan, fine_reason
        return plan, reason

    def _attempts(self, ids: tuple[int, ...], chains: list[int]) -> tuple[Plan | None, Reason]:
        """The chains' formations in turn: the first that passes, or the last one's reason. A
        team's flexing chains (`team_swing`) flex two of its robots, each choice of the rigid
        third in turn (the search's state has two robots' modes); its plan is in `ids`' order."""
        for chain in chains if len(ids) == 2 or self.config.team_swing else chains[:1]:
            if len(ids) == 3 and chain and not self._team_may_flex(ids, chain):
                reason = Reason.NO_PATH
                continue
            orders = _TEAM_FLEX_ORDERS if len(ids) == 3 and chain else [None]
            for order in orders:
                plan, reason = self._attempt(ids if order is None else tuple(ids[k] for k in order), chain)
                if plan is not None:
                    return (plan if order is None else plan.reordered(np.argsort(order))), _FEASIBLE_BY_CHAIN[chain]
        return None, reason

    def _team_may_flex(self, ids: tuple[int, ...], chain: int) -> bool:
        """Is there a path with every base of the team free in any of its modes (mode
        changes free, the bases not tested against each other)? A relaxation of each choice
        of the rigid robot at once: no path there (on the 2x pooling or the lattice) proves
        none for any, at one flood where the three tries take six."""
        cell = self._start_cell(ids)
        if cell is None:
            return False
        for coarse in (True, False):
            a, b, c = (self._union(k, chain, coarse) for k in ids)
            if not self._flood(ids[0], ids[1], chain, _RIGID, cell, coarse, (a, b & c)):
                return False
        return True

    def _stacks(self, ids: tuple[int, ...], chain: int, coarse: bool = False) -> tuple[np.ndarray | None, np.ndarray]:
        """The stacks the search takes for the first robot (None: its own) and for the robots
        after it: the second's, or for a team of three the AND of the second's and the
        third's, the third always rigid, and the flexing robots' modes that would bring
        their base against the third's cleared (on the 2x pooling, the AND of the poolings:
        optimistic still, so no path there proves none)."""
        if len(ids) == 2:
            return None, self._stack(ids[1], chain, coarse)
        third = self._stack(ids[2], 0, coarse)
        if not chain:
            return None, np.minimum(self._stack(ids[1], 0, coarse), third)
        modes, rest = self.chains[chain], self.chains[chain].rest
        flexing = []
        for k in ids[:2]:
            clear = compatible_modes([self.offsets[k], self.offsets[ids[2]]], [self.grasp_local[k], self.grasp_local[ids[2]]], modes)[:, rest]
            flexing.append(self._stack(k, chain, coarse) * clear[:, None, None, None])
        return flexing[0], flexing[1] & third

    def _attempt(self, ids: tuple[int, ...], chain: int) -> tuple[Plan | None, Reason]:
        i, j = ids[:2]
        modes, allowed = self.chains[chain], _RIGID
        if chain:
            allowed = compatible_modes([self.offsets[i], self.offsets[j]], [self.grasp_local[i], self.grasp_local[j]], modes)
        cell = self._start_cell(ids)
        if cell is None:
            return None, Reason.NO_PATH
        for coarse in (True, False):  # the 2x pooling first; the loop ends with the lattice's own stacks
            stacks = self._stacks(ids, chain, coarse)
            if not self._reaches(i, j, chain, allowed, cell, coarse, stacks):
                return None, Reason.NO_PATH
        stack_a, stack_b = stacks
        free, stack_a = self.space.object_free, self._stack(i, chain) if stack_a is None else stack_a
        reason, blocked = Reason.NO_PATH, False
        for _ in range(self.config.repairs + 1):
            # after a repair, ask the flood first: a search that finds nothing orders the
            # whole region it can reach through its heap (on a fallback lattice 2 s a pair)
            if blocked and not self._flood(i, j, chain, allowed, cell, False, (stack_a, stack_b)):
                return None, reason
            states = self._search(i, j, chain, allowed, cell, (stack_a, stack_b))
            if len(states) == 0:
                return None, reason
            plan, reason, where = self._trajectory(ids, (free, stack_a, stack_b), states, modes)
            if plan is not None:
                return plan, reason
            # lazy collision checking: block the cells around the failing pose, search again
            if not blocked:
                stack_b, blocked = stack_b.copy(), True
            beta, rho = where[4], where[4 + len(ids)]  # the second robot's mode there
            layer = int(np.argmin(np.abs(modes.betas - beta) + np.abs(modes.rhos - rho))) if chain else 0
            self._block_around(stack_b[layer], where)
        return None, reason

    def _block_around(self, mask: np.ndarray, config: np.ndarray) -> None:
        lat = self.lattice
        t, iy, ix = lat.nearest(*config[:3])
        mask[[(t + d) % lat.n_yaw for d in (-1, 0, 1)], max(iy - 1, 0) : iy + 2, max(ix - 1, 0) : ix + 2] = 0

    def _trajectory(self, pair, masks, states, modes: ModeChain) -> tuple[Plan | None, Reason, np.ndarray | None]:
        """Bezier synthesis of a lattice path: convex boxes grown along each run of constant
        modes, a mode change in place between runs, then the dense check. The path has a
        swing and a radial coordinate per robot of `pair` (a team's third robot never flexes:
        `_stacks`)."""
        lat, (free, stack_a, stack_b), robots = self.lattice, masks, len(pair)
        t_idx, y_idx, x_idx, mode_a, mode_b = decode(states, lat.shape, len(stack_b))
        modes_a = modes if len(stack_a) > 1 else RIGID
        modes_b = modes if len(stack_b) > 1 else RIGID
        # unwrap yaw indices so the path turns continuously
        steps = (np.diff(t_idx) + lat.n_yaw // 2) % lat.n_yaw - lat.n_yaw // 2
        t_unwrapped = t_idx[0] + np.concatenate([[0], np.cumsum(steps)])
        swings = [0.0] * (2 * robots)
        origin = np.array([lat.x0, lat.y0, -math.pi, *swings])
        scale = np.array([lat.step, lat.step, lat.yaw_step, *swings])
        half = np.array([0.5, 0.5, 0.5, *swings]) * scale
        configs = origin + np.stack([x_idx, y_idx, t_unwrapped, *[np.zeros_like(x_idx)] * (2 * robots)], axis=1) * scale
        configs[:, 3], configs[:, 4] = modes_a.betas[mode_a], modes_b.betas[mode_b]
        configs[:, 3 + robots], configs[:, 4 + robots] = modes_a.rhos[mode_a], modes_b.rhos[mode_b]
        changes = np.flatnonzero((np.diff(mode_a) != 0) | (np.diff(mode_b) != 0)) + 1
        runs = zip(np.concatenate([[0], changes]), np.concatenate([changes, [len(states)]]))
        points, lo, hi = [], [], []
        for begin, end in runs:
            if points:  # swing in place from the previous run's last cell
                a, b = configs[begin - 1], configs[begin]
                lo.append(np.minimum(a, b) - half)
                hi.append(np.maximum(a, b) + half)
            junctions, boxes = grow_boxes(
                free,
                stack_a[mode_a[begin]],
                stack_b[mode_b[begin]],
                t_unwrapped[begin:end],
                y_idx[begin:end],
                x_idx[begin:end],
                self.config.max_box_cells,
            )
            points.extend(begin + junctions)
            zeros = [np.zeros(len(boxes))] * (2 * robots)
            corners_lo = origin + np.stack([boxes[:, 4], boxes[:, 2], boxes[:, 0], *zeros], axis=1) * scale - half
            corners_hi = origin + np.stack([boxes[:, 5], boxes[:, 3], boxes[:, 1], *zeros], axis=1) * scale + half
            corners_lo[:, 3:] = corners_hi[:, 3:] = configs[begin, 3:]
            lo.extend(corners_lo)
            hi.extend(corners_hi)
        waypoints, lo, hi = configs[points], np.array(lo), np.array(hi)
        # start exactly at the object's pose on its table (yaw on the same branch)
        start = np.concatenate([self.start, swings])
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
        # last resort: from the start to the first cell (the move _start_cell verified), then
        # one straight segment per lattice step, each in its two cells' box
        configs = np.vstack([start, configs])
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
        flexes = plan.flexes  # a rigid formation keeps its reach and its bases apart by construction
        if flexes:
            reach = np.linalg.norm(bases[:, :, :2] - transform_points(obj, plan.grasp_local), axis=2)
            bad = (reach.min(axis=1) < robot_model.REACH_MIN) | (reach.max(axis=1) > robot_model.REACH_MAX)
            if bad.any():
                return Reason.REACH, configs[np.argmax(bad)]
        reason, where = self._collision(obj, list(bases.transpose(1, 0, 2)))
        if reason is None and flexes:
            body = self.space.base_body
            for a, b in itertools.combinations(range(bases.shape[1]), 2):
                where = first_collision(body, relative_pose(bases[:, a], bases[:, b]), body, self.config.base_clearance)
                if where is not None:
                    reason = Reason.BASE_BASE
                    break
        return (None, None) if reason is None else (reason, configs[where])

    def _collision(self, obj: np.ndarray, bases: list[np.ndarray]) -> tuple[Reason | None, int | None]:
        """The first test that fails and its first failing sample, for object poses (N, 3)
        against the walls and base poses (N, 3) each against walls, tables and the map
        bounds; (None, None) if all are clear by their clearances."""
        space, c = self.space, self.config
        first = first_collision(space.object_body, obj, space.object_obstacles, c.object_clearance, space.object_field)
        if first is not None:
            return Reason.OBJECT_WALL, first
        for poses in bases:
            first = first_collision(space.base_body, poses, space.base_obstacles, c.base_clearance, space.base_field)
            if first is not None:
                wall = collides(space.base_body, poses[first], space.object_obstacles, c.base_clearance)[0]
                return (Reason.BASE_WALL if wall else Reason.BASE_TABLE), first
            first = first_outside(poses, space.base_body.vertices[0], self.scenario.scene.bounds)
            if first is not None:
                return Reason.OUT_OF_BOUNDS, first
        return None, None
