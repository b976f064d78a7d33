"""Grasp configuration candidates (paper, Appendix A).

For every handle, 60 base positions evenly spaced on a 0.55 m circle around it, the base
facing the handle. A position is kept when the 0.686 x 0.517 m footprint lies in the map,
at least 2 cm clear of walls, tables and the object; when the arm reaches the handle with the gripper
horizontal at the table's grasp height and at the 0.45 m carry height without folding
into the chassis; and when the open gripper's approach corridor is clear of walls and of
the other handles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import shapely
import shapely.prepared
from shapely.geometry import LineString, Point

from cograsp_ms import robot_model
from cograsp_ms.scenario import Scenario
from cograsp_ms.specs import SpecError

SAMPLES_PER_HANDLE = 60
GRASP_RADIUS = 0.55
BASE_CLEARANCE = 0.02
"""Gap kept between a candidate's footprint and walls, tables and the object: a base that
starts touching a table collides with it as soon as it tracks a path."""
APPROACH_BACKOFF = 0.25
"""The gripper approaches from this far before the handle (pre-grasp)."""
GRIPPER_HALF_WIDTH = 0.05
"""Half width of the wrist and closed gripper (body 0.090 m wide, ROBOT_FACTS)."""
OPEN_GRIPPER_HALF_WIDTH = 0.0525 + 0.020 + 0.01
"""Open pads (0.0525 m travel each) plus pad thickness and a centimetre: what sweeps
past the neighbouring handles on the way in."""
FINGERTIP_REACH = 0.03
"""Fingertips reach past the grasp centre by about this much (ROBOT_FACTS: 0.156-0.164 m vs TCP 0.130)."""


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
def arm_reaches(height: float, distance: float = GRASP_RADIUS) -> bool:
    """IK of a horizontal grasp straight ahead at `height`, arm kept clear of the chassis."""
    result = robot_model.solve_horizontal_grasp((0.0, 0.0, 0.0), (distance, 0.0, height), 0.0)
    return result.reachable and robot_model.arm_clear_of_chassis(result.q)


def grasp_candidates(scenario: Scenario) -> list[Candidate]:
    heights = {round(scenario.rest_height + scenario.obj.thickness + h.height / 2, 4) for h in scenario.obj.handles}
    if not all(arm_reaches(h) for h in heights | {robot_model.CARRY_HEIGHT}):
        return []
    handles = scenario.handle_points()
    radius = max(h.radius for h in scenario.obj.handles)
    angles = 2 * math.pi * np.arange(SAMPLES_PER_HANDLE) / SAMPLES_PER_HANDLE
    walls = shapely.prepared.prep(scenario.walls) if not scenario.walls.is_empty else None
    out = []
    for k, (gx, gy) in enumerate(handles):
        others = shapely.union_all([Point(p).buffer(radius + 0.01) for j, p in enumerate(handles) if j != k])
        for a in angles:
            x, y, yaw = gx + GRASP_RADIUS * math.cos(a), gy + GRASP_RADIUS * math.sin(a), math.atan2(-math.sin(a), -math.cos(a))
            if not scenario.base_is_free((x, y, yaw), BASE_CLEARANCE):
                continue
            direction = np.array([-math.cos(a), -math.sin(a)])
            start = np.array([gx, gy]) - APPROACH_BACKOFF * direction
            corridor = LineString([start, np.array([gx, gy]) + FINGERTIP_REACH * direction]).buffer(OPEN_GRIPPER_HALF_WIDTH, cap_style="flat")
            arm = LineString([(x, y), (gx, gy)]).buffer(GRIPPER_HALF_WIDTH, cap_style="flat")
            if corridor.intersects(others) or (walls is not None and (walls.intersects(corridor) or walls.intersects(arm))):
                continue
            out.append(Candidate(x, y, float(gx), float(gy), yaw, k))
    return out


def require_candidates(scenario: Scenario) -> list[Candidate]:
    """Candidates, or a SpecError saying plainly that the scenario has none."""
    found = grasp_candidates(scenario)
    if not found:
        raise SpecError(
            f"{scenario.obj.source}: handles: no grasp candidate on table {scenario.table} of {scenario.scene.source} "
            "(every base position collides or the arm cannot reach)"
        )
    return found
