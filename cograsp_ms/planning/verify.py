"""Dense, exact check of a sampled transport trajectory against the scenario's polygons.

Independent of the lattice and its compiled collision kernels: shapely polygons, samples
at most 1 cm of travel (of the object centre and of each base centre) and 1 degree of
rotation apart. A trajectory is feasible only if every sample passes.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import shapely

from cograsp_ms import robot_model
from cograsp_ms.planning.formation import transform_points
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario

MAX_STEP = 0.01
MAX_TURN = np.deg2rad(1.0)


@dataclass(frozen=True)
class Check:
    ok: bool
    reason: Reason  # OK or the first failed test
    min_clearance_m: float
    reach_min_m: float
    reach_max_m: float


def _footprints(poses: np.ndarray):
    return shapely.polygons(transform_points(poses, robot_model.FOOTPRINT_CORNERS))


def _prepared(geometry):
    shapely.prepare(geometry)
    return geometry


def _clearance(obstacle, shapes, near: float = 0.25) -> float:
    """Exact smallest distance; only samples within `near` are measured (prepared
    dwithin finds them fast), all of them if none is that close."""
    if obstacle.is_empty:
        return np.inf
    close = shapely.dwithin(obstacle, shapes, near)
    return float(shapely.distance(obstacle, shapes[close] if close.any() else shapes).min())


def check_samples(scenario: Scenario, obj: np.ndarray, bases: np.ndarray, grasp_local: np.ndarray) -> Check:
    """`obj` (N, 3) object frames, `bases` (N, R, 3) base poses, `grasp_local` (R, 2) the
    grasped handles in the object frame. Samples must be dense enough."""
    robots = bases.shape[1]
    steps = np.concatenate(
        [np.linalg.norm(np.diff(obj[:, :2], axis=0), axis=1)] + [np.linalg.norm(np.diff(bases[:, i, :2], axis=0), axis=1) for i in range(robots)]
    )
    turns = np.abs(np.diff(np.concatenate([obj[:, 2:], bases[:, :, 2]], axis=1), axis=0))
    if len(obj) > 1 and (steps.max() > MAX_STEP + 1e-9 or turns.max() > MAX_TURN + 1e-9):
        return Check(False, Reason.TOO_SPARSE, 0.0, 0.0, 0.0)
    grasps = transform_points(obj, grasp_local)  # (N, R, 2)
    reach = np.linalg.norm(bases[:, :, :2] - grasps, axis=2)
    fail = dict(min_clearance_m=0.0, reach_min_m=float(reach.min()), reach_max_m=float(reach.max()))
    if reach.min() < robot_model.REACH_MIN or reach.max() > robot_model.REACH_MAX:
        return Check(False, Reason.REACH, **fail)
    walls, tables = _prepared(scenario.walls), _prepared(scenario.tables)
    bounds = _prepared(scenario.scene.bounds_shape)
    feet = [_footprints(bases[:, i]) for i in range(robots)]
    couples = list(itertools.combinations(feet, 2))
    if any(np.any(shapely.intersects(a, b)) for a, b in couples):
        return Check(False, Reason.BASE_BASE, **fail)
    ring = np.array(scenario.carried_outline.exterior.coords[:-1])
    objects = shapely.polygons(transform_points(obj, ring))
    if np.any(shapely.intersects(walls, objects)):
        return Check(False, Reason.OBJECT_WALL, **fail)
    for foot in feet:
        if np.any(shapely.intersects(walls, foot)):
            return Check(False, Reason.BASE_WALL, **fail)
        if np.any(shapely.intersects(tables, foot)):
            return Check(False, Reason.BASE_TABLE, **fail)
        if not np.all(shapely.contains(bounds, foot)):
            return Check(False, Reason.OUT_OF_BOUNDS, **fail)
    clearance = [_clearance(walls, objects)] + [_clearance(o, f) for f in feet for o in (walls, tables)]
    clearance += [float(shapely.distance(a, b).min()) for a, b in couples]
    return Check(True, Reason.OK, min(clearance), fail["reach_min_m"], fail["reach_max_m"])
