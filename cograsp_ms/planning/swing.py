"""Formation flexibility: the swing angles a grasp candidate's base may take while carrying.

A base swings by an angle beta about its grasped handle: it keeps its 0.55 m to the
handle (the reach annulus holds by construction) and keeps facing it, so the handle stays
where it was in the base frame; the arm turns the gripper's yaw by -beta relative to the
base and the grasp itself does not move. A swing mode is usable when

- the arm follows the swing continuously from the carry posture (IK on one branch every
  degree, arm clear of the chassis) — the same for every candidate, since every
  candidate's handle sits straight ahead at the carry height;
- the footprint, over the whole arc from 0 to beta, stays clear of the carried object.

Two modes are compatible when the two swung footprints keep apart (the unswung pair
always is: the bases do not overlap at the grasp).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import shapely

from cograsp_ms import robot_model
from cograsp_ms.planning.formation import swung

ARC_STEP = math.radians(0.5)
"""Spacing of the footprints tested along a swing arc (corners move < 1 cm between them)."""
OBJECT_CLEARANCE = 0.01
"""Gap kept between a swung footprint and the carried object (or the other base)."""
MAX_JOINT_JUMP = math.radians(5.0)
"""Largest joint change between IK solutions one degree of swing apart (else a branch jump)."""


@lru_cache(maxsize=64)
def arm_follows_swing(beta: float) -> bool:
    """Can the arm keep the gripper on the handle while the base swings from 0 to beta?"""
    point = (robot_model.GRASP_RADIUS, 0.0, robot_model.CARRY_HEIGHT)
    q = robot_model.solve_horizontal_grasp((0.0, 0.0, 0.0), point, 0.0).q
    steps = max(int(math.ceil(abs(math.degrees(beta)))), 1)
    for b in np.linspace(0.0, beta, steps + 1)[1:]:
        result = robot_model.solve_horizontal_grasp((0.0, 0.0, 0.0), point, -b, seed=q)
        if not (result.reachable and robot_model.arm_clear_of_chassis(result.q)) or np.abs(result.q - q).max() > MAX_JOINT_JUMP:
            return False
        q = result.q
    return True


def _footprints(offset, anchor, betas) -> np.ndarray:
    """Footprint polygons (object frame) of a base swung to each angle of `betas`."""
    poses = np.atleast_2d(swung(offset, anchor, betas))
    return np.array([robot_model.footprint_polygon(p) for p in poses])


def usable_modes(outline, offset, anchor, betas) -> np.ndarray:
    """Boolean per angle of `betas`: arm follows and the swept footprint clears `outline`
    (the carried object, object frame)."""
    usable = np.zeros(len(betas), dtype=bool)
    for k, beta in enumerate(betas):
        if beta == 0.0:
            usable[k] = True
            continue
        if not arm_follows_swing(float(beta)):
            continue
        arc = np.linspace(0.0, beta, max(int(math.ceil(abs(beta) / ARC_STEP)), 1) + 1)
        usable[k] = not np.any(shapely.dwithin(_footprints(offset, anchor, arc), outline, OBJECT_CLEARANCE))
    return usable


def compatible_modes(offsets, anchors, betas) -> np.ndarray:
    """(K, K) uint8: 1 where base 0 at betas[a] and base 1 at betas[b] keep apart."""
    feet = [_footprints(offsets[k], anchors[k], betas) for k in range(2)]
    allowed = np.array([[not shapely.dwithin(fa, fb, OBJECT_CLEARANCE) for fb in feet[1]] for fa in feet[0]], dtype=np.uint8)
    rigid = np.flatnonzero(np.asarray(betas) == 0.0)
    allowed[rigid, rigid] = 1
    return allowed
