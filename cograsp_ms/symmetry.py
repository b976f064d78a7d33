"""The rotational symmetry of an object, and with it the physical identity of a scenario.

An object placed at yaw y and at y + d is the same physical scenario when the rotation by d
about the object's origin (the point that goes on the table centre) maps its outline onto
itself and its handle set onto itself (same positions, radii and heights): the scene, the
map, the candidates (up to order) and every label are then the same. Such twins must not be
on both sides of a train / test split. `symmetry_group` finds these rotations from the spec;
`physical_yaw` folds a yaw into the group's fundamental interval, so two scenarios are twins
exactly when scene, table and folded yaw agree.

Every rotation that maps the outline to itself sends the outline's farthest vertex from
the origin to a vertex at the same distance, so those vertices give all candidate angles;
each is then checked on the whole geometry within `tolerance` metres.
"""

from __future__ import annotations

import math

import numpy as np
from shapely import affinity
from shapely.geometry import Polygon

from cograsp_ms.specs import ObjectSpec

TOLERANCE = 1e-4
"""Metres: outlines and handles closer than this are the same (well under a lattice cell)."""


def symmetry_group(obj: ObjectSpec, tolerance: float = TOLERANCE) -> tuple[float, ...]:
    """Yaw offsets in [0, 2 pi) that map the object onto itself, ascending, starting at 0.
    The group is cyclic, so its size n gives the period 2 pi / n."""
    vertices = np.asarray(obj.polygon, dtype=float)
    radii = np.hypot(vertices[:, 0], vertices[:, 1])
    far = int(np.argmax(radii))
    reference = math.atan2(vertices[far, 1], vertices[far, 0])
    angles = {0.0}
    for k in np.flatnonzero(np.abs(radii - radii[far]) <= tolerance):
        angle = (math.atan2(vertices[k, 1], vertices[k, 0]) - reference) % (2 * math.pi)
        if angle > 1e-9 and angle < 2 * math.pi - 1e-9 and _maps_onto_itself(obj, angle, tolerance):
            angles.add(angle)
    return tuple(sorted(angles))


def period(obj: ObjectSpec, tolerance: float = TOLERANCE) -> float:
    """The smallest positive yaw offset that maps the object onto itself (2 pi if none)."""
    return 2 * math.pi / len(symmetry_group(obj, tolerance))


def physical_yaw(yaw: float, period_rad: float) -> float:
    """`yaw` folded into [0, period): equal for two yaws of twin scenarios (to rounding)."""
    folded = yaw % period_rad
    return 0.0 if period_rad - folded < 1e-9 else folded


def yaw_distance(a: float, b: float, period_rad: float) -> float:
    """Angular distance between two yaws of one object, modulo its symmetry period."""
    d = (a - b) % period_rad
    return min(d, period_rad - d)


def _maps_onto_itself(obj: ObjectSpec, angle: float, tolerance: float) -> bool:
    outline = Polygon(obj.polygon)
    turned = affinity.rotate(outline, angle, origin=(0, 0), use_radians=True)
    if outline.exterior.hausdorff_distance(turned.exterior) > tolerance:
        return False
    c, s = math.cos(angle), math.sin(angle)
    rotation = np.array([[c, -s], [s, c]])
    handles = np.array([[*h.position, h.radius, h.height] for h in obj.handles], dtype=float)
    moved = handles.copy()
    moved[:, :2] = handles[:, :2] @ rotation.T
    unmatched = list(range(len(handles)))
    for h in moved:
        match = next((k for k in unmatched if np.all(np.abs(handles[k] - h) <= tolerance)), None)
        if match is None:
            return False
        unmatched.remove(match)
    return True
