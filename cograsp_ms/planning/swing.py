"""Formation flexibility: the poses a grasp candidate's base may take, relative to its
grasped handle, while carrying.

A refinement offers each base a chain of modes, stepped through one neighbour at a time
in place: swing modes (an angle beta about the handle at the grasp's 0.55 m) or radial
modes (a move rho along the line to the handle, within the reach annulus). Either way
the base keeps facing its handle, so the handle stays straight ahead in the base frame:
the arm turns the gripper's yaw by -beta relative to the base and reaches 0.55 m + rho,
and the grasp itself does not move. A mode is usable when

- the arm follows the change continuously from the carry posture (IK on one branch every
  degree and centimetre, arm clear of the chassis): the same for every candidate, since
  every candidate's handle sits straight ahead at the carry height;
- the footprint, over the whole way from the unflexed pose, stays clear of the carried
  object.

Two modes of two bases are compatible when their footprints keep apart (the unflexed
pair always is: the bases do not overlap at the grasp).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import shapely

from cograsp_ms import robot_model
from cograsp_ms.planning.formation import flexed

ARC_STEP = math.radians(0.5)
"""Spacing of the footprints tested along a swing arc (corners move < 1 cm between them)."""
RADIAL_STEP = 0.005
"""Spacing of the footprints tested along a radial move (m)."""
OBJECT_CLEARANCE = 0.01
"""Gap kept between a flexed footprint and the carried object (or the other base)."""
MAX_JOINT_JUMP = math.radians(5.0)
"""Largest joint change between IK solutions one degree of swing or a centimetre of radial
move apart (else a branch jump)."""


@dataclass(frozen=True)
class ModeChain:
    """One refinement's modes of a base, in the order the search steps through them: mode
    k is the swing `betas[k]` (rad) with the radial move `rhos[k]` (m); `rest` is the
    unflexed mode (0, 0), where every search starts."""

    betas: np.ndarray
    rhos: np.ndarray

    @classmethod
    def swing(cls, degrees) -> ModeChain:
        betas = np.unique(np.deg2rad(np.append(degrees, 0.0)))
        return cls(betas, np.zeros_like(betas))

    @classmethod
    def radial(cls, metres) -> ModeChain:
        rhos = np.unique(np.append(np.asarray(metres, dtype=float), 0.0))
        return cls(np.zeros_like(rhos), rhos)

    def __len__(self) -> int:
        return len(self.betas)

    @property
    def rest(self) -> int:
        return int(np.flatnonzero((self.betas == 0.0) & (self.rhos == 0.0))[0])

    def costs(self, weight: float) -> np.ndarray:
        """The search's cost of each step between neighbouring modes: `weight` (the paper's
        w_F) times the way the base moves on the object (its swing arc, its radial move)."""
        return weight * robot_model.GRASP_RADIUS * np.diff(self.betas) + weight * np.abs(np.diff(self.rhos))

    def key(self) -> tuple:
        return tuple(self.betas), tuple(self.rhos)


RIGID = ModeChain(np.zeros(1), np.zeros(1))
"""The rigid formation: one mode, unflexed."""


def _way(beta: float, rho: float) -> np.ndarray:
    """(N, 2): (beta, rho) from the unflexed mode to (beta, rho), a footprint's spacing apart."""
    n = max(int(math.ceil(abs(beta) / ARC_STEP)), int(math.ceil(abs(rho) / RADIAL_STEP)), 1) + 1
    return np.stack([np.linspace(0.0, beta, n), np.linspace(0.0, rho, n)], axis=1)


@lru_cache(maxsize=64)
def arm_follows(beta: float, rho: float = 0.0) -> bool:
    """Can the arm keep the gripper on the handle while the base swings from 0 to beta and
    moves from 0 to rho along the line to the handle?"""
    point = (robot_model.GRASP_RADIUS, 0.0, robot_model.CARRY_HEIGHT)
    q = robot_model.solve_horizontal_grasp((0.0, 0.0, 0.0), point, 0.0).q
    steps = max(int(math.ceil(abs(math.degrees(beta)))), int(math.ceil(abs(rho) / 0.01)), 1)
    for b, r in zip(np.linspace(0.0, beta, steps + 1)[1:], np.linspace(0.0, rho, steps + 1)[1:]):
        result = robot_model.solve_horizontal_grasp((0.0, 0.0, 0.0), (point[0] + r, 0.0, point[2]), -b, seed=q)
        if not (result.reachable and robot_model.arm_clear_of_chassis(result.q)) or np.abs(result.q - q).max() > MAX_JOINT_JUMP:
            return False
        q = result.q
    return True


def _footprints(offset, anchor, betas, rhos) -> np.ndarray:
    """Footprint polygons (object frame) of a base flexed to each (beta, rho)."""
    poses = np.atleast_2d(flexed(offset, anchor, betas, rhos))
    return np.array([robot_model.footprint_polygon(p) for p in poses])


def usable_modes(outline, offset, anchor, chain: ModeChain) -> np.ndarray:
    """Boolean per mode of `chain`: the arm follows and the swept footprint clears
    `outline` (the carried object, object frame)."""
    usable = np.zeros(len(chain), dtype=bool)
    for k, (beta, rho) in enumerate(zip(chain.betas, chain.rhos)):
        if beta == 0.0 and rho == 0.0:
            usable[k] = True
            continue
        if not arm_follows(float(beta), float(rho)):
            continue
        way = _way(float(beta), float(rho))
        usable[k] = not np.any(shapely.dwithin(_footprints(offset, anchor, way[:, 0], way[:, 1]), outline, OBJECT_CLEARANCE))
    return usable


def compatible_modes(offsets, anchors, chain: ModeChain) -> np.ndarray:
    """(K, K) uint8: 1 where base 0 in mode a and base 1 in mode b keep apart."""
    feet = [_footprints(offsets[k], anchors[k], chain.betas, chain.rhos) for k in range(2)]
    allowed = np.array([[not shapely.dwithin(fa, fb, OBJECT_CLEARANCE) for fb in feet[1]] for fa in feet[0]], dtype=np.uint8)
    allowed[chain.rest, chain.rest] = 1
    return allowed
