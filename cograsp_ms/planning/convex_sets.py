"""Convex polygons packed into arrays, for the compiled collision kernels.

Obstacles (wall pieces, tables) and moving bodies (object pieces, base footprint) are
each a set of convex polygons: vertices padded to a common count, plus bounding circles
for a cheap reject before the separating-axis test.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from shapely.geometry import Polygon

from cograsp_ms.prisms import convex_pieces


@dataclass(frozen=True)
class ConvexSet:
    vertices: np.ndarray  # (P, K, 2), counter-clockwise, padded by repeating the last vertex
    counts: np.ndarray  # (P,) int64
    centres: np.ndarray  # (P, 2) bounding-circle centres
    radii: np.ndarray  # (P,)

    @classmethod
    def from_polygons(cls, polygons: list[Polygon]) -> ConvexSet:
        pieces = [piece for poly in polygons for piece in convex_pieces(poly)]
        if not pieces:
            return cls(np.zeros((0, 3, 2)), np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros(0))
        rings = []
        for piece in pieces:
            ring = np.array(piece.exterior.coords[:-1], dtype=float)
            if not Polygon(ring).exterior.is_ccw:
                ring = ring[::-1]
            rings.append(ring)
        k = max(len(r) for r in rings)
        verts = np.stack([np.vstack([r, np.repeat(r[-1:], k - len(r), axis=0)]) for r in rings])
        counts = np.array([len(r) for r in rings], dtype=np.int64)
        centres = np.array([r.mean(axis=0) for r in rings])
        radii = np.array([np.linalg.norm(r - c, axis=1).max() for r, c in zip(rings, centres)])
        return cls(verts, counts, centres, radii)

    @cached_property
    def radius(self) -> float:
        """Radius of a circle about the origin enclosing every piece (for a moving body)."""
        return float(np.max(np.linalg.norm(self.centres, axis=1) + self.radii)) if len(self.radii) else 0.0
