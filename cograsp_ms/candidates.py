"""Grasp configuration candidates (paper, Appendix A).

For every handle, 60 base positions evenly spaced on a 0.55 m circle around it, the base
facing the handle. A position is kept when the 0.686 x 0.517 m footprint lies in the map,
at least 2 cm clear of walls, tables and the object; when the arm reaches the handle with the gripper
horizontal at the table's grasp height and at the 0.45 m carry height without folding
into the chassis; and when the open gripper's approach corridor is clear of walls and of
the other handles.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import shapely

from cograsp_ms import robot_model
from cograsp_ms.scenario import Scenario

SAMPLES_PER_HANDLE = 60
BASE_CLEARANCE = 0.02
"""Gap kept between a candidate's footprint and walls, tables and the object: a base that
starts touching a table collides with it as soon as it tracks a path."""
APPROACH_BACKOFF = 0.25
"""The gripper approaches from this far before the handle (pre-grasp)."""
GRIPPER_HALF_WIDTH = 0.05
"""Half width of the wrist and closed gripper (body 0.090 m wide, ROBOT_FACTS)."""
OPEN_GRIPPER_HALF_WIDTH = robot_model.GRIPPER_OPEN_TRAVEL + 0.020 + 0.01
"""Open pads (0.0525 m travel each) plus pad thickness and a centimetre: what sweeps
past the neighbouring handles on the way in."""
FINGERTIP_REACH = 0.03
"""Fingertips reach past the grasp centre by about this much (ROBOT_FACTS: 0.156-0.164 m vs TCP 0.130)."""
HANDLE_CLEARANCE = 0.01
"""The open gripper's corridor keeps this clear of the other handles (m)."""
CHUNK = 256
"""Handles filtered per vectorised batch (bounded memory; a progress step)."""


@dataclass(frozen=True)
class Candidate:
    """G = (x_r, y_r, x_g, y_g, base yaw, handle id)."""

    x_r: float
    y_r: float
    x_g: float
    y_g: float
    yaw: float
    handle: int

    def as_list(self) -> list[float]:
        return [self.x_r, self.y_r, self.x_g, self.y_g, self.yaw, self.handle]

    @property
    def base_pose(self) -> tuple[float, float, float]:
        return (self.x_r, self.y_r, self.yaw)


@lru_cache(maxsize=16)
def arm_reaches(height: float, distance: float = robot_model.GRASP_RADIUS) -> bool:
    """IK of a horizontal grasp straight ahead at `height`, arm kept clear of the chassis."""
    result = robot_model.solve_horizontal_grasp((0.0, 0.0, 0.0), (distance, 0.0, height), 0.0)
    return result.reachable and robot_model.arm_clear_of_chassis(result.q)


def grasp_candidates(scenario: Scenario, progress=None) -> list[Candidate]:
    """The base positions that pass every filter, handle by handle, counter-clockwise from
    +x around each; none when the arm cannot reach the handles' heights. Each filter is a
    vectorised shapely call over a chunk of handles' samples, and the other handles are
    found through an STRtree, so the time grows linearly with the number of handles;
    `progress(done)` is called with the number of handles done after each chunk."""
    obj = scenario.obj
    heights = {round(scenario.rest_height + obj.handle_centre_z(k), 4) for k in range(len(obj.handles))}
    if not all(arm_reaches(h) for h in heights | {robot_model.CARRY_HEIGHT}):
        return []
    handles = scenario.handle_points()
    neighbours = _Neighbours(handles, max(h.radius for h in obj.handles) + HANDLE_CLEARANCE)
    found = []
    for first in range(0, len(handles), CHUNK):
        found += _candidates_of(scenario, np.arange(first, min(first + CHUNK, len(handles))), neighbours)
        if progress is not None:
            progress(min(first + CHUNK, len(handles)))
    return found


def _candidates_of(scenario: Scenario, ks: np.ndarray, neighbours: _Neighbours) -> list[Candidate]:
    """The candidates of handles `ks` (indices into the scenario's handles)."""
    angles = 2 * np.pi * np.arange(SAMPLES_PER_HANDLE) / SAMPLES_PER_HANDLE
    handle = np.repeat(ks, SAMPLES_PER_HANDLE)
    outward = np.tile(np.column_stack([np.cos(angles), np.sin(angles)]), (len(ks), 1))
    grasp = neighbours.points[handle]
    base = grasp + robot_model.GRASP_RADIUS * outward
    yaw = np.arctan2(-outward[:, 1], -outward[:, 0])
    keep = np.flatnonzero(scenario.bases_free(np.column_stack([base, yaw]), BASE_CLEARANCE) & ~neighbours.crowded[handle])
    start, end = grasp[keep] + APPROACH_BACKOFF * outward[keep], grasp[keep] - FINGERTIP_REACH * outward[keep]
    corridor = _strips(start, end, OPEN_GRIPPER_HALF_WIDTH)
    clear = ~neighbours.meet_others(corridor, handle[keep])
    if not scenario.walls.is_empty:
        shapely.prepare(scenario.walls)
        arm = _strips(base[keep], grasp[keep], GRIPPER_HALF_WIDTH)
        clear &= ~(shapely.intersects(scenario.walls, corridor) | shapely.intersects(scenario.walls, arm))
    return [
        Candidate(float(base[n, 0]), float(base[n, 1]), float(grasp[n, 0]), float(grasp[n, 1]), float(yaw[n]), int(handle[n])) for n in keep[clear]
    ]


def _strips(start: np.ndarray, end: np.ndarray, half_width: float) -> np.ndarray:
    """Rectangles (N,) of `half_width` about the segments start -> end (N, 2), flat ends."""
    along = (end - start) / np.linalg.norm(end - start, axis=1, keepdims=True)
    side = half_width * np.column_stack([-along[:, 1], along[:, 0]])
    return shapely.polygons(np.stack([start + side, start - side, end - side, end + side], axis=1))


class _Neighbours:
    """The handle axes in an STRtree: which approach corridors pass within `reach` of a
    handle other than their own. The cost grows with the handles near each corridor, not
    with all of them."""

    def __init__(self, points: np.ndarray, reach: float):
        self.points, self.reach = points, reach
        self.tree = shapely.STRtree(shapely.points(points))
        handle, other = self.tree.query(shapely.points(points), predicate="dwithin", distance=reach)
        self.crowded = np.zeros(len(points), dtype=bool)
        """Handles with another within `reach` of their axis: blocked from every side (each
        corridor crosses its own handle's axis), so densely packed handles are settled
        without looking at their corridors."""
        self.crowded[handle[handle != other]] = True

    def meet_others(self, corridors: np.ndarray, own: np.ndarray) -> np.ndarray:
        corridor, other = self.tree.query(corridors, predicate="dwithin", distance=self.reach)
        meets = np.zeros(len(corridors), dtype=bool)
        meets[corridor[other != own[corridor]]] = True
        return meets
