"""Vertical prisms from plan-view polygons, for the simulator's collision and visual shapes.

PhysX collides convex shapes, so a non-convex panel (T, L, asymmetric) becomes a few
convex pieces: constrained Delaunay triangles merged greedily while the union stays
convex (Hertel-Mehlhorn style), which keeps the piece count small and avoids slivers.
Mesh files are written once per geometry into a content-addressed cache.
"""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from cograsp_ms.writing import write_text_atomic

_CACHE = Path(tempfile.gettempdir()) / "cograsp-ms-meshes"


def is_rectangle(shape: Polygon) -> bool:
    return len(shape.exterior.coords) == 5 and abs(shape.minimum_rotated_rectangle.area - shape.area) < 1e-9


def convex_pieces(shape: Polygon) -> list[Polygon]:
    """Convex polygons whose union is `shape` (the shape itself when already convex)."""
    shape = shapely.normalize(shape)
    if abs(shape.convex_hull.area - shape.area) < 1e-9:
        return [shape]
    pieces = [p for p in shapely.constrained_delaunay_triangles(shape).geoms if p.area > 1e-12]
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                if pieces[i].intersection(pieces[j]).length < 1e-9:
                    continue  # not sharing an edge
                union = shapely.union(pieces[i], pieces[j])
                if abs(union.convex_hull.area - union.area) < 1e-9:
                    pieces[i] = shapely.normalize(union.convex_hull)
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return pieces


def rectangle_box(shape: Polygon) -> tuple[np.ndarray, np.ndarray, float]:
    """(centre xy, half sizes xy, yaw) of a rectangle."""
    coords = np.array(shape.exterior.coords[:4])
    edge_a, edge_b = coords[1] - coords[0], coords[2] - coords[1]
    yaw = float(np.arctan2(edge_a[1], edge_a[0]))
    half = np.array([np.linalg.norm(edge_a), np.linalg.norm(edge_b)]) / 2
    return coords.mean(axis=0), half, yaw


def prism_mesh_file(shape: Polygon, height: float) -> str:
    """OBJ file of `shape` extruded from z = 0 to `height` (cached by content)."""
    key = hashlib.sha1(np.round(np.array(shape.exterior.coords), 6).tobytes() + repr(round(height, 6)).encode()).hexdigest()[:16]
    out = _CACHE / f"prism_{key}.obj"
    if not out.exists():
        import trimesh  # 0.8 s to import: only the simulator's meshes need it, not the planner's convex pieces

        triangles = [np.array(t.exterior.coords[:3]) for t in shapely.constrained_delaunay_triangles(shape).geoms]
        vertices, faces = np.unique(np.concatenate(triangles).round(9), axis=0, return_inverse=True)
        faces = faces.reshape(-1, 3)
        # counter-clockwise seen from above, as extrude_triangulation expects
        a, b, c = (vertices[faces[:, k]] for k in range(3))
        cw = np.cross(b - a, c - a) < 0
        faces[cw] = faces[cw][:, ::-1]
        mesh = trimesh.creation.extrude_triangulation(vertices, faces, height)
        write_text_atomic(out, trimesh.exchange.obj.export_obj(mesh))
    return str(out)
