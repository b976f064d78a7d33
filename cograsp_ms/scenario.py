"""A scenario: scene + object + table + yaw, validated and frozen.

The one source of geometry: the ManiSkill task builds the simulated scene from it and the
planner takes its 2-D model (polygons, occupancy raster) from it, so the two cannot drift.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon

from cograsp_ms import robot_model
from cograsp_ms.planning.formation import transform_points
from cograsp_ms.specs import TABLE_CLEARANCE, ObjectSpec, Room, SceneSpec, SpecError, load_object, load_scene

KEYWORDS = {"table": "table", "yaw": "yaw", "yaw_rad": "yaw_rad"}
FLAGS = {"table": "--table", "yaw": "--yaw", "yaw_rad": "--yaw-rad"}


def _integer_or_none(value, name: str, required: bool = False) -> None:
    if (value is None and not required) or (isinstance(value, numbers.Integral) and not isinstance(value, bool)):
        return
    raise SpecError(f"{name}: expected an integer, got {value!r}")


def yaw_grid(count: int) -> np.ndarray:
    """`count` orientations evenly spaced over [-pi, pi) (the paper's grids: 24 and 10)."""
    return -math.pi + 2 * math.pi * np.arange(count) / count


@dataclass(frozen=True)
class Scenario:
    scene: SceneSpec
    obj: ObjectSpec
    table: int
    yaw: float

    @classmethod
    def load(cls, scene: str, obj: str, table: int, yaw_index: int | None = None, yaw_rad: float | None = None, flags: bool = False) -> Scenario:
        """From shipped names or spec paths; the yaw is an index into the scene's grid or
        radians. Errors name the Python keywords (table, yaw, yaw_rad), or with `flags` the
        command line's (--table, --yaw, --yaw-rad)."""
        name = FLAGS if flags else KEYWORDS
        _integer_or_none(table, name["table"], required=True)
        _integer_or_none(yaw_index, name["yaw"])
        if yaw_rad is not None and (isinstance(yaw_rad, bool) or not isinstance(yaw_rad, numbers.Real)):
            raise SpecError(f"{name['yaw_rad']}: expected a number of radians, got {yaw_rad!r}")
        scene_spec, obj_spec = load_scene(scene), load_object(obj)
        if yaw_rad is None:
            index = 0 if yaw_index is None else int(yaw_index)
            if not 0 <= index < scene_spec.orientations:
                raise SpecError(f"{scene_spec.source}: {name['yaw']}: index {index} outside the scene's {scene_spec.orientations} orientations")
            yaw_rad = float(yaw_grid(scene_spec.orientations)[index])
        scenario = cls(scene_spec, obj_spec, int(table), float(yaw_rad))
        scenario.validate(flags)
        return scenario

    def validate(self, flags: bool = False) -> None:
        name = FLAGS if flags else KEYWORDS
        n = len(self.scene.tables)
        if not 0 <= self.table < n:
            raise SpecError(f"{self.scene.source}: {name['table']}: index {self.table} outside the scene's {n} tables")
        if not math.isfinite(self.yaw):
            raise SpecError(f"{name['yaw_rad']}: expected a finite angle, got {self.yaw}")
        self._check_table_heights()
        if self.object_shape().intersects(self.walls):
            raise SpecError(f"{self.obj.source}: polygon: on table {self.table} of {self.scene.source} the object overlaps a wall")
        for i, pose in enumerate(self.scene.parking):
            if not self.base_is_free(pose):
                raise SpecError(f"{self.scene.source}: parking[{i}]: robot footprint collides with a wall, table or the object")

    def validate_every_yaw(self) -> bool:
        """`validate()` at this yaw; True when it then holds at every yaw too: the disc the
        object sweeps about its table centre is clear of the walls and of every parking
        footprint, so nothing the yaw changes can fail (a split validates a (scene, object,
        table) once instead of each of its scenarios). False: check each yaw itself."""
        self.validate()
        x, y, _ = self.start_pose
        radius = float(np.hypot(*np.asarray(self.obj.polygon).T).max())
        segments = 16
        disc = Point(x, y).buffer(radius / math.cos(math.pi / (4 * segments)), quad_segs=segments)  # circumscribed polygon
        if disc.intersects(self.walls):
            return False
        feet = [robot_model.footprint_polygon(pose) for pose in self.scene.parking]
        return not any(disc.intersects(foot) for foot in feet)

    def _check_table_heights(self) -> None:
        """Carried by its tallest-standing handle at the carry height, the object's
        underside clears every table by TABLE_CLEARANCE; a table that is too tall is the
        scene's fault (the object spec alone guarantees it clears the floor)."""
        centre_z = max(self.obj.handle_centre_z(k) for k in range(len(self.obj.handles)))
        underside = robot_model.CARRY_HEIGHT - centre_z
        i = max(range(len(self.scene.tables)), key=lambda k: self.scene.tables[k].height)
        height = self.scene.tables[i].height
        if underside < height + TABLE_CLEARANCE:
            raise SpecError(
                f"{self.scene.source}: tables[{i}].height: a {height:.3f} m table is too tall for {self.obj.source}: carried at "
                f"{robot_model.CARRY_HEIGHT} m its underside ({underside:.3f} m) must clear every table by {TABLE_CLEARANCE} m"
            )

    # ------------------------------------------------------------------ poses
    @property
    def table_spec(self):
        return self.scene.tables[self.table]

    @property
    def start_pose(self) -> tuple[float, float, float]:
        """Object frame (x, y, yaw) on its table."""
        c = self.table_spec.centre
        return (c[0], c[1], self.yaw)

    @property
    def rest_height(self) -> float:
        """Height of the object's underside resting on its table."""
        return self.table_spec.height

    @cached_property
    def goal_room(self) -> Room:
        """Nearest room without a table on the other side of the corridor."""
        start_room = self.scene.room_of(self.table_spec.centre)
        occupied = {r.id for t in self.scene.tables if (r := self.scene.room_of(t.centre))}
        free = [r for r in self.scene.rooms if r.side != start_room.side and r.id not in occupied]
        here = np.array(self.table_spec.centre)
        return min(free, key=lambda r: float(np.linalg.norm(np.array(r.centre) - here)))

    @property
    def goal(self) -> tuple[float, float]:
        return self.goal_room.centre

    # ------------------------------------------------------------------ plan-view geometry
    @cached_property
    def carried_outline(self) -> Polygon:
        """The object's plan outline with its handles (which stick out past the boundary):
        what must clear the walls while carried."""
        discs = [Point(h.position).buffer(h.radius, quad_segs=4) for h in self.obj.handles]
        return shapely.union_all([self.obj.shape, *discs])

    def carried_pieces(self) -> list[Polygon]:
        """Convex pieces covering `carried_outline` in the object frame: the panel's pieces
        and one octagon around each handle (circumscribed, so conservative)."""
        octagon = Point(0, 0).buffer(1.0, quad_segs=2)
        scale = 1.0 / np.cos(np.pi / 8)
        return [self.obj.shape] + [
            affinity.translate(affinity.scale(octagon, h.radius * scale, h.radius * scale, origin=(0, 0)), *h.position) for h in self.obj.handles
        ]

    def object_shape(self, pose=None) -> Polygon:
        x, y, yaw = self.start_pose if pose is None else pose
        return affinity.translate(affinity.rotate(self.obj.shape, yaw, origin=(0, 0), use_radians=True), x, y)

    def handle_points(self, pose=None) -> np.ndarray:
        """World (x, y) of every handle, shape (n, 2)."""
        x, y, yaw = self.start_pose if pose is None else pose
        local = np.array([h.position for h in self.obj.handles])
        c, s = math.cos(yaw), math.sin(yaw)
        return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])

    @cached_property
    def walls(self):
        """Union of the walls: obstacles for bases and object alike."""
        return shapely.union_all(self.scene.wall_shapes)

    @cached_property
    def tables(self):
        """Union of the tables: obstacles for the bases only (the carried object clears them)."""
        return shapely.union_all([t.shape for t in self.scene.tables])

    def base_is_free(self, base_xy_yaw, clearance: float = 0.0) -> bool:
        """The footprint, grown by `clearance`, lies in the map clear of walls, tables and
        the object on its table."""
        return bool(self.bases_free(np.array([base_xy_yaw], dtype=float), clearance)[0])

    def bases_free(self, poses: np.ndarray, clearance: float = 0.0) -> np.ndarray:
        """`base_is_free` of many base poses (N, 3) at once: one vectorised shapely call
        per test, so candidate generation stays fast with thousands of handles."""
        foot = robot_model.footprint_polygon((0.0, 0.0, 0.0))
        grown = foot.buffer(clearance, join_style="mitre") if clearance > 0 else foot
        placed = [shapely.polygons(transform_points(poses, np.array(f.exterior.coords[:-1]))) for f in (foot, grown)]
        return shapely.contains(self._bounds_prepared, placed[0]) & ~shapely.intersects(self._base_obstacles, placed[1])

    @cached_property
    def _bounds_prepared(self):
        bounds = self.scene.bounds_shape
        shapely.prepare(bounds)
        return bounds

    @cached_property
    def _base_obstacles(self):
        """Walls, tables and the object on its table, prepared for repeated queries."""
        obstacles = shapely.union_all([self.walls, self.tables, self.object_shape()])
        shapely.prepare(obstacles)
        return obstacles

    # ------------------------------------------------------------------ raster
    @cached_property
    def map_extent(self) -> tuple[float, float, float]:
        """(centre x, centre y, side) of the square the map camera sees: the bounds plus a margin."""
        (x0, y0), (x1, y1) = self.scene.bounds
        side = max(x1 - x0, y1 - y0) * 1.05
        return ((x0 + x1) / 2, (y0 + y1) / 2, side)

    def pixel_centres(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """World x, y of each pixel centre of a `size` x `size` map image (image up = +x,
        image right = -y, as the top-down map camera sees it)."""
        cx, cy, side = self.map_extent
        offsets = (np.arange(size) + 0.5) / size * side - side / 2
        xs = cx - offsets[:, None] * np.ones((1, size))
        ys = cy - offsets[None, :] * np.ones((size, 1))
        return xs, ys

    def occupancy(self, size: int) -> dict[str, np.ndarray]:
        """Boolean rasters of walls, tables and the object (with its handles) on the map
        camera's pixel grid."""
        xs, ys = self.pixel_centres(size)
        radius = max(h.radius for h in self.obj.handles)
        handles = shapely.union_all([Point(p).buffer(radius) for p in self.handle_points()])
        return {
            "walls": shapely.contains_xy(self.walls, xs, ys),
            "tables": shapely.contains_xy(self.tables, xs, ys),
            "object": shapely.contains_xy(shapely.union(self.object_shape(), handles), xs, ys),
        }
