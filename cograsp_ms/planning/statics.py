"""Can two (or more) friction grasps on vertical handles hold the object at all?

Each gripper pinches a vertical cylinder between two pads. It can push the handle up or
down by friction (at most 2 mu F) and resist only a small moment about horizontal axes
(the pads' contact patches are a few centimetres). So the object's weight must be
carried mostly by the two vertical forces: its centre of mass must lie close to the
line through the two handles (the rest is a moment the grippers must resist), and the
lever along that line must not demand more than the pads' friction.

The limits are conservative calibrations of measured full-physics carries
(benchmarks/execute_agreement.py, 30 runs): every run whose moment per gripper was at
most 0.66 N m held, every run at 0.74 N m or more slipped (and so did vertical loads of
28 N per gripper). Dynamic loads of the carry (<= 0.35 m/s^2) add a few percent.

Three grasps or more whose handles are not in a line carry the weight by vertical forces
alone (the paper's N-robot team): forces that carry the weight and balance its moments
(the most even of them), each within the pad's limit; whatever moment vertical
forces cannot take (handles in a line) is shared by the grippers as for a pair. And
whatever friction allows, the arms together lift at most their payload (0.5 kg each):
an object of 1.2 kg needs three robots.
"""

from __future__ import annotations

import numpy as np

from cograsp_ms import robot_model
from cograsp_ms.specs import ObjectSpec

GRAVITY = 9.81
MOMENT_LIMIT = 0.5
"""Moment about a horizontal axis one gripper may be asked to resist (N m)."""
FORCE_LIMIT = 20.0
"""Vertical force one gripper may be asked for (N): half the pads' friction 2 mu F = 40 N."""


def centre_of_mass(obj: ObjectSpec) -> np.ndarray:
    """Plan position of the centre of mass: panel and handles of uniform density."""
    panel = obj.shape
    masses = [panel.area * obj.thickness] + [np.pi * h.radius**2 * h.height for h in obj.handles]
    points = [np.array(panel.centroid.coords[0])] + [np.array(h.position) for h in obj.handles]
    return np.average(points, axis=0, weights=masses)


def hold_loads(obj: ObjectSpec, a: int, b: int) -> tuple[float, float]:
    """(moment per gripper N m, largest vertical force per gripper N) to hold the object
    statically by handles a and b."""
    ha, hb = np.array(obj.handles[a].position), np.array(obj.handles[b].position)
    com = centre_of_mass(obj)
    span = np.linalg.norm(hb - ha)
    u = (hb - ha) / span
    rel = com - ha
    along = float(np.dot(rel, u)) / span  # 0 at a, 1 at b
    across = abs(u[0] * rel[1] - u[1] * rel[0])
    weight = obj.mass * GRAVITY
    return weight * across / 2, weight * max(abs(1 - along), abs(along))


def team_loads(obj: ObjectSpec, handles) -> tuple[float, float]:
    """(moment per gripper N m, largest vertical force per gripper N) to hold the object
    statically by three or more handles: vertical forces that carry the weight exactly and
    balance its moments as far as they can (least squares; of those, the most even ones);
    the moment they leave (handles in a line) is shared by the grippers."""
    arms = np.array([obj.handles[k].position for k in handles], dtype=float) - centre_of_mass(obj)
    n, weight = len(arms), obj.mass * GRAVITY
    even = np.full(n, weight / n)
    spread = np.linalg.svd(np.ones((1, n)))[2][1:].T  # (n, n - 1): changes that keep the total
    change = np.linalg.lstsq(arms.T @ spread, -arms.T @ even, rcond=None)[0]
    forces = even + spread @ change
    return float(np.linalg.norm(arms.T @ forces)) / n, float(np.abs(forces).max())


def can_hold(obj: ObjectSpec, a: int, b: int) -> bool:
    return can_hold_team(obj, (a, b))


def can_hold_team(obj: ObjectSpec, handles) -> bool:
    """Do friction grasps on these distinct handles (two or more) hold the object, within
    the arms' payload?"""
    if obj.mass > robot_model.ARM_PAYLOAD * len(handles):
        return False
    moment, force = hold_loads(obj, *handles) if len(handles) == 2 else team_loads(obj, handles)
    return moment <= MOMENT_LIMIT and force <= FORCE_LIMIT
