"""Scene and object specification files (JSON): loading and validation.

A spec that loads is safe to build: every problem is reported as one `SpecError` line
naming the file and the field, before anything touches the simulator. The format is
documented in docs/FORMATS.md.
"""

from __future__ import annotations

import difflib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from cograsp_ms import robot_model
from cograsp_ms.errors import InputError
from cograsp_ms.paths import ASSET_DIR

HANDLE_BOUNDARY_TOLERANCE = 0.03
"""A handle's centre must lie within this distance of the object's boundary (m)."""
BOUNDARY_SLACK = 1e-7
"""Rounding slack on that limit, so a handle exactly 3 cm in passes from every edge."""
HANDLE_MIN_OVERLAP = 0.002
"""A handle stands on the panel: its cylinder overlaps the outline by at least this, or by
its radius if thinner (centre on the edge), so the carried outline is one polygon (m)."""
GRIP_MARGIN = 0.01
"""Room the open gripper keeps on each side of a handle it closes on (m)."""
MAX_HANDLE_RADIUS = round(robot_model.GRIPPER_OPEN_TRAVEL - GRIP_MARGIN, 6)
"""Thickest handle the open gripper (2 x GRIPPER_OPEN_TRAVEL) takes with GRIP_MARGIN to spare."""
TABLE_CLEARANCE = 0.05
"""The carried object's underside clears every table top (and so the floor) by this much (m)."""
MAX_HANDLE_CENTRE_Z = round(robot_model.CARRY_HEIGHT - TABLE_CLEARANCE, 6)
"""Highest a handle's centre may sit above the object's underside: held there at the carry
height, the underside is TABLE_CLEARANCE above the floor."""
MAX_PAYLOAD = robot_model.ARM_PAYLOAD * max(robot_model.TEAM_SIZES)
"""Three Gen3-lites carry 0.5 kg each (CPK); an object over 1 kg needs three."""
MAX_ORIENTATIONS = 3600
"""Largest yaw grid a scene may ask for (a tenth of a degree)."""
MAX_MAGNITUDE = 1e6
"""Largest magnitude of any number in a spec (m, rad, kg): beyond it the geometry overflows."""

OBJECT_FIELDS = ("name", "polygon", "thickness", "mass", "handles")
HANDLE_FIELDS = ("position", "radius", "height")
SCENE_FIELDS = ("name", "bounds", "wall_height", "walls", "rooms", "passages", "tables", "parking", "orientations")
ROOM_FIELDS = ("id", "polygon", "centre", "side")
PASSAGE_FIELDS = ("id", "polygon")
TABLE_FIELDS = ("centre", "yaw", "size", "height")


class SpecError(InputError):
    """A spec file is malformed; the message names the file and the field."""


@dataclass(frozen=True)
class Handle:
    position: tuple[float, float]
    radius: float
    height: float


@dataclass(frozen=True)
class ObjectSpec:
    """A flat panel seen from above; its frame's origin goes on the table centre."""

    name: str
    polygon: tuple[tuple[float, float], ...]
    thickness: float
    mass: float
    handles: tuple[Handle, ...]
    source: str

    @property
    def shape(self) -> Polygon:
        return Polygon(self.polygon)

    @property
    def robots_needed(self) -> int:
        return robots_needed(self.mass)

    def handle_centre_z(self, k: int) -> float:
        """Height of handle k's centre above the object's underside (handles stand on the panel)."""
        return self.thickness + self.handles[k].height / 2


@dataclass(frozen=True)
class Room:
    id: str
    polygon: tuple[tuple[float, float], ...]
    centre: tuple[float, float]
    side: str

    @property
    def shape(self) -> Polygon:
        return Polygon(self.polygon)


@dataclass(frozen=True)
class Passage:
    id: str
    polygon: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Table:
    centre: tuple[float, float]
    yaw: float
    size: tuple[float, float]
    height: float

    @property
    def shape(self) -> Polygon:
        hx, hy = self.size[0] / 2, self.size[1] / 2
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        corners = [(x * c - y * s + self.centre[0], x * s + y * c + self.centre[1]) for x, y in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]
        return Polygon(corners)


@dataclass(frozen=True)
class SceneSpec:
    name: str
    bounds: tuple[tuple[float, float], tuple[float, float]]
    wall_height: float
    walls: tuple[tuple[tuple[float, float], ...], ...]
    rooms: tuple[Room, ...]
    passages: tuple[Passage, ...]
    tables: tuple[Table, ...]
    parking: tuple[tuple[float, float, float], ...]
    """At least two base poses; a task with n robots starts them at the first n."""
    orientations: int
    source: str

    @property
    def wall_shapes(self) -> list[Polygon]:
        return [Polygon(w) for w in self.walls]

    @property
    def bounds_shape(self) -> Polygon:
        (x0, y0), (x1, y1) = self.bounds
        return shapely.box(x0, y0, x1, y1)

    def room_of(self, point) -> Room | None:
        p = Point(point)
        return next((r for r in self.rooms if r.shape.contains(p)), None)


class _Fields:
    """Typed access to a JSON object, raising SpecError naming file and field. `fields`
    are the names the object may hold: any other is rejected at once, with the closest
    known name (a misspelt optional field would otherwise be silently ignored)."""

    def __init__(self, source: str, data, fields: tuple[str, ...], prefix: str = ""):
        self.source, self.prefix = source, prefix
        if not isinstance(data, dict):
            self.fail("", "expected a JSON object")
        self.data = data
        for key in data:
            if key not in fields:
                close = difflib.get_close_matches(key, fields, n=1, cutoff=0.5)
                hint = f"did you mean {close[0]!r}?" if close else f"known fields: {', '.join(fields)}"
                self.fail(key, f"unknown field ({hint})")

    def fail(self, field: str, problem: str):
        name = f"{self.prefix}{field}" if field else (self.prefix.rstrip(".") or "top level")
        raise SpecError(f"{self.source}: {name}: {problem}")

    def get(self, field: str, default=...):
        if field not in self.data:
            if default is ...:
                self.fail(field, "missing field")
            return default
        return self.data[field]

    def sub(self, field: str, value, fields: tuple[str, ...], index: int | None = None) -> _Fields:
        key = f"{field}[{index}]" if index is not None else field
        return _Fields(self.source, value, fields, f"{self.prefix}{key}.")

    def string(self, field: str, default=...) -> str:
        value = self.get(field, default)
        if not isinstance(value, str) or not value:
            self.fail(field, f"expected a non-empty string, got {value!r}")
        return value

    def number(self, field: str, default=..., positive: bool = False) -> float:
        value = self.get(field, default)
        return self.as_number(field, value, positive)

    def as_number(self, field: str, value, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(field, f"expected a number, got {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            self.fail(field, f"expected a finite number, got {value!r}")
        if abs(value) > MAX_MAGNITUDE:
            self.fail(field, f"{_short(value)} is out of range (at most {MAX_MAGNITUDE:g} in magnitude)")
        if positive and value <= 0:
            self.fail(field, f"must be positive, got {value!r}")
        return float(value)

    def integer(self, field: str, default=..., minimum: int = 1, maximum: int | None = None) -> int:
        value = self.get(field, default)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(field, f"expected an integer, got {_short(value)}")
        if value < minimum:
            self.fail(field, f"must be at least {minimum}, got {_short(value)}")
        if maximum is not None and value > maximum:
            self.fail(field, f"must be at most {maximum}, got {_short(value)}")
        return value

    def array(self, field: str, default=...) -> list:
        value = self.get(field, default)
        if not isinstance(value, list):
            self.fail(field, f"expected a list, got {type(value).__name__}")
        return value

    def vector(self, field: str, value, length: int) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != length:
            self.fail(field, f"expected a list of {length} numbers, got {_short(value)}")
        return tuple(self.as_number(f"{field}[{i}]", v) for i, v in enumerate(value))

    def polygon(self, field: str, value, counter_clockwise: bool = True) -> tuple[tuple[float, float], ...]:
        if not isinstance(value, list):
            self.fail(field, f"expected a list of [x, y] vertices, got {type(value).__name__}")
        points = tuple(self.vector(f"{field}[{i}]", v, 2) for i, v in enumerate(value))
        if len(points) < 3:
            self.fail(field, f"a polygon needs at least 3 vertices, got {len(points)}")
        if shapely.MultiPoint(points).convex_hull.area <= 0:
            self.fail(field, "polygon has zero area (its vertices are collinear)")
        shape = Polygon(points)
        if not shape.is_valid or shape.area <= 0:
            self.fail(field, f"polygon is self-intersecting or degenerate ({shapely.is_valid_reason(shape)})")
        if counter_clockwise and not shape.exterior.is_ccw:
            self.fail(field, "vertices must be counter-clockwise")
        return points

    def inside(self, field: str, shape, area: Polygon, what: str) -> None:
        if not area.buffer(1e-6).contains(shape):
            self.fail(field, f"{what} lies (partly) outside the bounds")


def _short(value) -> str:
    """repr of a value, cut to a readable length (a spec may hold a 4000-digit number)."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:37]}..."


def _read_json(path: Path):
    """The parsed file; every way reading or parsing can fail becomes one SpecError line."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SpecError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise SpecError(f"{path}: is a folder, not a spec file") from None
    except UnicodeDecodeError as err:
        raise SpecError(f"{path}: not UTF-8 text (byte {err.start}: {err.reason})") from None
    except json.JSONDecodeError as err:
        raise SpecError(f"{path}: not valid JSON (line {err.lineno}, column {err.colno}: {err.msg})") from None
    except RecursionError:
        raise SpecError(f"{path}: not a spec: JSON nested too deeply") from None
    except ValueError as err:  # e.g. an integer literal longer than Python converts
        raise SpecError(f"{path}: not valid JSON ({_short(str(err))})") from None
    except OSError as err:  # permission denied, symlink loop, name too long, ...
        raise SpecError(f"{path}: cannot read ({err.strerror or err})") from None


def _exists(path: Path) -> bool:
    try:
        return path.exists()
    except OSError:  # e.g. a name too long for the file system
        return False


def resolve(kind: str, name_or_path: str | Path) -> Path:
    """A shipped spec name (e.g. "long_bar") or a path to a spec file."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".json" or _exists(candidate):
        return candidate
    shipped = ASSET_DIR / kind / f"{name_or_path}.json"
    if not _exists(shipped):
        names = sorted(p.stem for p in (ASSET_DIR / kind).glob("*.json"))
        raise SpecError(f"{name_or_path}: unknown {kind[:-1]} name (shipped: {', '.join(names)}; or give a .json path)")
    return shipped


def robots_needed(mass: float) -> int:
    """Fewest robots whose arms lift `mass` kg together (two at least)."""
    return max(min(robot_model.TEAM_SIZES), math.ceil(round(mass / robot_model.ARM_PAYLOAD, 9)))


def load_object(name_or_path: str | Path) -> ObjectSpec:
    path = resolve("objects", name_or_path)
    f = _Fields(str(path), _read_json(path), OBJECT_FIELDS)
    polygon = f.polygon("polygon", f.get("polygon"))
    thickness = f.number("thickness", positive=True)
    if thickness > MAX_HANDLE_CENTRE_Z:
        f.fail(
            "thickness",
            f"carried by its handles at {robot_model.CARRY_HEIGHT} m, a {thickness:g} m thick panel would not "
            f"clear the floor by {TABLE_CLEARANCE} m (at most {MAX_HANDLE_CENTRE_Z:.2f} m)",
        )
    mass = f.number("mass", positive=True)
    if mass > MAX_PAYLOAD:
        f.fail("mass", f"{mass} kg exceeds the payload of {max(robot_model.TEAM_SIZES)} arms ({MAX_PAYLOAD} kg)")
    raw = f.array("handles")
    if len(raw) < (team := robots_needed(mass)):
        f.fail("handles", f"a {mass} kg object needs {team} robots, so at least {team} handles, got {len(raw)}")
    handles = tuple(_handle(f.sub("handles", item, HANDLE_FIELDS, i)) for i, item in enumerate(raw))
    spec = ObjectSpec(f.string("name", path.stem), polygon, thickness, mass, handles, str(path))
    _check_handles(f, spec)
    return spec


def _handle(h: _Fields) -> Handle:
    position = h.vector("position", h.get("position"), 2)
    radius = h.number("radius", positive=True)
    if radius > MAX_HANDLE_RADIUS:
        h.fail(
            "radius",
            f"a {200 * radius:.1f} cm thick handle does not fit the open gripper ({200 * robot_model.GRIPPER_OPEN_TRAVEL:.1f} cm "
            f"opening, {100 * GRIP_MARGIN:.0f} cm to spare each side): radius at most {MAX_HANDLE_RADIUS} m",
        )
    return Handle(position, radius, h.number("height", positive=True))


def _check_handles(f: _Fields, spec: ObjectSpec) -> None:
    """Where the handles stand: on the panel near its edge (the grippers reach them from
    outside), none overlapping another, each carried clear of the floor. Vectorised, so a
    spec with thousands of handles loads in well under a second."""
    shape = spec.shape
    points = shapely.points([h.position for h in spec.handles])
    radii = np.array([h.radius for h in spec.handles])
    gaps = shapely.distance(shape.exterior, points)
    if (k := _first(gaps > HANDLE_BOUNDARY_TOLERANCE + BOUNDARY_SLACK)) is not None:
        f.fail(
            f"handles[{k}].position",
            f"handle centre is {gaps[k] * 100:.1f} cm from the object's boundary (at most {HANDLE_BOUNDARY_TOLERANCE * 100:.0f} cm)",
        )
    depth = radii - shapely.distance(shape, points)
    needed = np.minimum(radii, HANDLE_MIN_OVERLAP)
    if (k := _first(depth < needed - BOUNDARY_SLACK)) is not None:
        where = f"lies {-depth[k] * 1000:.1f} mm outside the outline" if depth[k] <= 0 else f"overlaps it by only {depth[k] * 1000:.1f} mm"
        f.fail(
            f"handles[{k}].position", f"the handle must stand on the panel, but its cylinder {where} (at least {needed[k] * 1000:.1f} mm of overlap)"
        )
    if (pair := _first_overlap(points, radii)) is not None:
        f.fail(f"handles[{pair[0]}].position", f"duplicates handles[{pair[1]}] (the two cylinders overlap)")
    for k in range(len(spec.handles)):
        if (z := spec.handle_centre_z(k)) > MAX_HANDLE_CENTRE_Z:
            f.fail(
                f"handles[{k}].height",
                f"held at its middle at {robot_model.CARRY_HEIGHT} m, a handle this tall puts the object's "
                f"underside at {robot_model.CARRY_HEIGHT - z:.3f} m, less than {TABLE_CLEARANCE} m above the floor "
                f"(thickness + height / 2 at most {MAX_HANDLE_CENTRE_Z:.2f} m)",
            )


def _first(mask: np.ndarray) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if len(hits) else None


def _first_overlap(points: np.ndarray, radii: np.ndarray) -> tuple[int, int] | None:
    """(k, j), j < k, of the first handle k whose cylinder overlaps an earlier one j (an
    STRtree finds the near pairs: linear in the number of handles, not quadratic)."""
    near, other = shapely.STRtree(points).query(points, predicate="dwithin", distance=2 * radii.max())
    xy = shapely.get_coordinates(points)
    hit = (other < near) & (np.linalg.norm(xy[near] - xy[other], axis=1) < radii[near] + radii[other])
    if not hit.any():
        return None
    order = np.lexsort((other[hit], near[hit]))[0]
    return int(near[hit][order]), int(other[hit][order])


def load_scene(name_or_path: str | Path) -> SceneSpec:
    path = resolve("scenes", name_or_path)
    f = _Fields(str(path), _read_json(path), SCENE_FIELDS)
    lo, hi = _bounds(f)
    area = shapely.box(lo[0], lo[1], hi[0], hi[1])
    walls = tuple(f.polygon(f"walls[{i}]", w, counter_clockwise=False) for i, w in enumerate(f.array("walls")))
    for i, w in enumerate(walls):
        f.inside(f"walls[{i}]", Polygon(w), area, "wall")
    rooms = _rooms(f, area)
    passages = tuple(
        Passage(p.string("id"), p.polygon("polygon", p.get("polygon")))
        for p in (f.sub("passages", item, PASSAGE_FIELDS, i) for i, item in enumerate(f.array("passages", [])))
    )
    tables = _tables(f, area, shapely.union_all([Polygon(w) for w in walls]) if walls else Polygon())
    raw_parking = f.array("parking")
    if len(raw_parking) < 2:
        f.fail("parking", "expected at least two robot poses [x, y, yaw]")
    parking = tuple(f.vector(f"parking[{i}]", p, 3) for i, p in enumerate(raw_parking))
    for i, pose in enumerate(parking):
        f.inside(f"parking[{i}]", robot_model.footprint_polygon(pose), area, "robot footprint")
    overlap = robot_model.overlapping_bases(parking)
    if overlap is not None:
        f.fail(f"parking[{overlap[1]}]", f"robot footprint overlaps parking[{overlap[0]}]'s")
    scene = SceneSpec(
        f.string("name", path.stem),
        (lo, hi),
        f.number("wall_height", 1.0, positive=True),
        walls,
        rooms,
        passages,
        tables,
        parking,
        f.integer("orientations", 24, maximum=MAX_ORIENTATIONS),
        str(path),
    )
    _check_free_rooms(f, scene)
    return scene


def _bounds(f: _Fields) -> tuple[tuple[float, float], tuple[float, float]]:
    raw = f.get("bounds")
    if not isinstance(raw, list) or len(raw) != 2:
        f.fail("bounds", "expected [[xmin, ymin], [xmax, ymax]]")
    lo, hi = (f.vector(f"bounds[{i}]", v, 2) for i, v in enumerate(raw))
    if not (lo[0] < hi[0] and lo[1] < hi[1]):
        f.fail("bounds", "expected xmin < xmax and ymin < ymax")
    return lo, hi


def _rooms(f: _Fields, area: Polygon) -> tuple[Room, ...]:
    rooms = []
    for i, item in enumerate(f.array("rooms")):
        r = f.sub("rooms", item, ROOM_FIELDS, i)
        room = Room(r.string("id"), r.polygon("polygon", r.get("polygon")), r.vector("centre", r.get("centre"), 2), r.string("side"))
        r.inside("polygon", room.shape, area, "room")
        if not room.shape.contains(Point(room.centre)):
            r.fail("centre", "room centre lies outside the room polygon")
        if any(room.id == other.id for other in rooms):
            r.fail("id", f"duplicate room id {room.id!r}")
        rooms.append(room)
    return tuple(rooms)


def _tables(f: _Fields, area: Polygon, wall_union) -> tuple[Table, ...]:
    tables = []
    for i, item in enumerate(f.array("tables")):
        t = f.sub("tables", item, TABLE_FIELDS, i)
        size = t.vector("size", t.get("size"), 2)
        if min(size) <= 0:
            t.fail("size", f"table sides must be positive, got {list(size)}")
        table = Table(t.vector("centre", t.get("centre"), 2), t.number("yaw", 0.0), size, t.number("height", positive=True))
        t.inside("centre", table.shape, area, "table")
        if table.shape.intersects(wall_union):
            t.fail("centre", "table overlaps a wall")
        if any(table.shape.intersects(other.shape) for other in tables):
            t.fail("centre", "table overlaps another table")
        tables.append(table)
    if not tables:
        f.fail("tables", "a scene needs at least one table")
    return tuple(tables)


def _check_free_rooms(f: _Fields, scene: SceneSpec) -> None:
    """Every table stands in a room with a free room (the goal) across the corridor."""
    occupied = {room.id for t in scene.tables if (room := scene.room_of(t.centre))}
    for i, table in enumerate(scene.tables):
        room = scene.room_of(table.centre)
        if room is None:
            f.fail(f"tables[{i}].centre", "table is in no room, so it has no side of the corridor")
        if not any(r.side != room.side and r.id not in occupied for r in scene.rooms):
            f.fail(f"tables[{i}]", f"no free room on the other side of the corridor from room {room.id!r}")
