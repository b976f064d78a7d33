"""Seeded objects of several outline families, as ordinary object spec dictionaries.

Outlines (`SHAPES`): bars, plates, L, T, U, cross, ring (an annulus cut open by a 4 cm
slit, since an outline is one polygon without holes), hexagon, and irregular
star-shaped polygons. Each is scaled so its longest side lies in the drawn size range
and no point lies farther than floor_plans.OBJECT_RADIUS from its centre (it turns on
any generated table). Handles stand on the boundary (their axis on an edge), spaced
evenly along every edge long enough to take one, as many as the perimeter allows up to
`MAX_HANDLES`. Mass and handle dimensions stay within the limits the validator enforces
(specs.py): the spec is validated when written (procedural/write.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Polygon

from cograsp_ms.procedural.floor_plans import OBJECT_RADIUS, _mm

SHAPES = ("bar", "plate", "l", "t", "u", "cross", "ring", "hexagon", "irregular")
MAX_HANDLES = 12
HANDLE_RADIUS, HANDLE_HEIGHT = 0.015, 0.10
"""The shipped objects' handles (m)."""
CORNER_GAP = 0.08
"""Handles keep this far from an outline's vertices (m): the gripper closes on a handle
from outside the edge, not across a corner."""


@dataclass(frozen=True)
class ObjectRanges:
    size: tuple[float, float] = (0.4, 1.6)
    """Longest side of the outline's bounding box (m), before the OBJECT_RADIUS cap."""
    width: tuple[float, float] = (0.08, 0.25)
    """Width of a bar and of the arms of L, T, U, cross and ring (m)."""
    mass: tuple[float, float] = (0.4, 1.0)
    handle_spacing: tuple[float, float] = (0.2, 0.35)


def _outline(shape: str, rng: np.random.Generator, ranges: ObjectRanges) -> Polygon:
    """The unscaled outline of `shape` (about 1 m across), arms `w` wide relative to it."""
    w = float(rng.uniform(*ranges.width))
    aspect = float(rng.uniform(0.5, 1.0))
    box = shapely.box
    if shape == "bar":
        return box(-0.5, -w / 2, 0.5, w / 2)
    if shape == "plate":
        return box(-0.5, -aspect / 2, 0.5, aspect / 2)
    if shape == "hexagon":
        return Polygon([(0.5 * math.cos(a), 0.5 * aspect * math.sin(a)) for a in np.arange(6) * math.pi / 3])
    if shape == "irregular":
        angles = np.sort(rng.uniform(0, 2 * math.pi, int(rng.integers(6, 10))))
        radii = rng.uniform(0.3, 0.5, len(angles))
        return Polygon(np.c_[radii * np.cos(angles), radii * np.sin(angles)]).buffer(0)
    if shape == "ring":
        ring = shapely.Point(0, 0).buffer(0.5, quad_segs=6).difference(shapely.Point(0, 0).buffer(0.5 - w, quad_segs=6))
        return ring.difference(box(-0.02, -0.6, 0.02, 0.0))
    h = aspect / 2
    pieces = {
        "l": [box(-0.5, -h, 0.5, -h + w), box(-0.5, -h, -0.5 + w, h)],
        "t": [box(-0.5, h - w, 0.5, h), box(-w / 2, -h, w / 2, h)],
        "u": [box(-0.5, -h, 0.5, -h + w), box(-0.5, -h, -0.5 + w, h), box(0.5 - w, -h, 0.5, h)],
        "cross": [box(-0.5, -w / 2, 0.5, w / 2), box(-w / 2, -h, w / 2, h)],
    }[shape]
    return shapely.union_all(pieces)


def _handles(outline: Polygon, spacing: float) -> list[list[float]]:
    """Handle axes on the outline's edges: evenly spaced from CORNER_GAP in on an edge
    longer than 2 CORNER_GAP, at the middle of a shorter one (the facets of a curve), the
    longest edges first; a point nearer than 0.6 `spacing` to one kept is dropped, and
    at most MAX_HANDLES are kept."""
    coords = np.asarray(outline.exterior.coords)
    edges = sorted(((float(np.linalg.norm(b - a)), k, a, b) for k, (a, b) in enumerate(zip(coords[:-1], coords[1:]))), key=lambda e: (-e[0], e[1]))
    placed = []
    for length, _, a, b in edges:
        usable = length - 2 * CORNER_GAP
        count = int(usable // spacing) + 1 if usable >= 0 else 1
        for t in np.linspace(CORNER_GAP, length - CORNER_GAP, count) if count > 1 else [length / 2]:
            placed.append((a + (b - a) * t / length).tolist())
    keep = []
    for point in placed:
        if all(math.dist(point, other) > 0.6 * spacing for other in keep):
            keep.append(point)
    return keep[:MAX_HANDLES]


def random_object(shape: str, name: str, seed, ranges: ObjectRanges = ObjectRanges()) -> dict:
    """An object spec dictionary (docs/FORMATS.md) of outline `shape`, drawn from `seed`."""
    if shape not in SHAPES:
        raise ValueError(f"unknown object shape {shape!r} (known: {', '.join(SHAPES)})")
    rng = np.random.default_rng(seed)
    outline = _outline(shape, rng, ranges)
    minx, miny, maxx, maxy = outline.bounds
    outline = affinity.translate(outline, -(minx + maxx) / 2, -(miny + maxy) / 2)
    scale = float(rng.uniform(*ranges.size)) / max(maxx - minx, maxy - miny)
    reach = max(math.hypot(x, y) for x, y in outline.exterior.coords)
    scale = min(scale, (OBJECT_RADIUS - 0.05) / reach)  # handles stick out up to a radius past the edge
    outline = shapely.orient_polygons(affinity.scale(outline, scale, scale, origin=(0, 0)).simplify(1e-4))
    vertices = np.asarray(outline.exterior.coords)[:-1]
    return {
        "name": name,
        "polygon": _mm(vertices.tolist()),
        "thickness": 0.02,
        "mass": _mm(float(rng.uniform(*ranges.mass))),
        "handles": [
            {"position": _mm(p), "radius": HANDLE_RADIUS, "height": HANDLE_HEIGHT}
            for p in _handles(outline, float(rng.uniform(*ranges.handle_spacing)))
        ],
    }
