"""Scene and object specification files (JSON): loading and validation.

A spec that loads is safe to build: every problem is reported as one `SpecError` line
naming the file and the field, before anything touches the simulator. The format is
documented in docs/FORMATS.md.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import shapely
from shapely.geometry import Point, Polygon

from cograsp_ms.paths import ASSET_DIR

HANDLE_BOUNDARY_TOLERANCE = 0.03
"""A handle's centre must lie within this distance of the object's boundary (m)."""
MAX_PAYLOAD = 1.0
"""Two Gen3-lites carry 0.5 kg each (CPK)."""


class SpecError(ValueError):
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
    parking: tuple[tuple[float, float, float], tuple[float, float, float]]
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
    """Typed access to a JSON object, raising SpecError naming file and field."""

    def __init__(self, source: str, data, prefix: str = ""):
        self.source, self.prefix = source, prefix
        if not isinstance(data, dict):
            self.fail("", "expected a JSON object")
        self.data = data

    def fail(self, field: str, problem: str):
        name = f"{self.prefix}{field}" if field else (self.prefix.rstrip(".") or "top level")
        raise SpecError(f"{self.source}: {name}: {problem}")

    def get(self, field: str, default=...):
        if field not in self.data:
            if default is ...:
                self.fail(field, "missing field")
            return default
        return self.data[field]

    def sub(self, field: str, value, index: int | None = None) -> _Fields:
        key = f"{field}[{index}]" if index is not None else field
        return _Fields(self.source, value, f"{self.prefix}{key}.")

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
        if not math.isfinite(value):
            self.fail(field, f"expected a finite number, got {value!r}")
        if positive and value <= 0:
            self.fail(field, f"must be positive, got {value!r}")
        return float(value)

    def integer(self, field: str, default=..., minimum: int = 1) -> int:
        value = self.get(field, default)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(field, f"expected an integer, got {value!r}")
        if value < minimum:
            self.fail(field, f"must be at least {minimum}, got {value}")
        return value

    def array(self, field: str, default=...) -> list:
        value = self.get(field, default)
        if not isinstance(value, list):
            self.fail(field, f"expected a list, got {type(value).__name__}")
        return value

    def vector(self, field: str, value, length: int) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != length:
            self.fail(field, f"expected a list of {length} numbers, got {value!r}")
        return tuple(self.as_number(f"{field}[{i}]", v) for i, v in enumerate(value))

    def polygon(self, field: str, value, counter_clockwise: bool = True) -> tuple[tuple[float, float], ...]:
        if not isinstance(value, list):
            self.fail(field, f"expected a list of [x, y] vertices, got {type(value).__name__}")
        points = tuple(self.vector(f"{field}[{i}]", v, 2) for i, v in enumerate(value))
        if len(points) < 3:
            self.fail(field, f"a polygon needs at least 3 vertices, got {len(points)}")
        shape = Polygon(points)
        if not shape.is_valid or shape.area <= 0:
            self.fail(field, f"polygon is self-intersecting or degenerate ({shapely.is_valid_reason(shape)})")
        if counter_clockwise and not shape.exterior.is_ccw:
            self.fail(field, "vertices must be counter-clockwise")
        return points


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise SpecError(f"{path}: file not found") from None
    except json.JSONDecodeError as err:
        raise SpecError(f"{path}: not valid JSON (line {err.lineno}, column {err.colno}: {err.msg})") from None


def resolve(kind: str, name_or_path: str | Path) -> Path:
    """A shipped spec name (e.g. "long_bar") or a path to a spec file."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".json" or candidate.exists():
        return candidate
    shipped = ASSET_DIR / kind / f"{name_or_path}.json"
    if not shipped.exists():
        names = sorted(p.stem for p in (ASSET_DIR / kind).glob("*.json"))
        raise SpecError(f"{name_or_path}: unknown {kind[:-1]} name (shipped: {', '.join(names)}; or give a .json path)")
    return shipped


def load_object(name_or_path: str | Path) -> ObjectSpec:
    path = resolve("objects", name_or_path)
    f = _Fields(str(path), _read_json(path))
    polygon = f.polygon("polygon", f.get("polygon"))
    shape = Polygon(polygon)
    thickness = f.number("thickness", positive=True)
    mass = f.number("mass", positive=True)
    if mass > MAX_PAYLOAD:
        f.fail("mass", f"{mass} kg exceeds the two arms' payload of {MAX_PAYLOAD} kg")
    raw = f.array("handles")
    if len(raw) < 2:
        f.fail("handles", f"two robots need at least 2 handles, got {len(raw)}")
    handles = []
    for i, item in enumerate(raw):
        h = f.sub("handles", item, i)
        pos = h.vector("position", h.get("position"), 2)
        radius = h.number("radius", positive=True)
        height = h.number("height", positive=True)
        gap = shape.exterior.distance(Point(pos))
        if gap > HANDLE_BOUNDARY_TOLERANCE:
            h.fail("position", f"handle centre is {gap * 100:.1f} cm from the object's boundary (at most {HANDLE_BOUNDARY_TOLERANCE * 100:.0f} cm)")
        for j, other in enumerate(handles):
            if math.dist(pos, other.position) < radius + other.radius:
                h.fail("position", f"duplicates handles[{j}] (the two cylinders overlap)")
        handles.append(Handle(pos, radius, height))
    return ObjectSpec(f.string("name", path.stem), polygon, thickness, mass, tuple(handles), str(path))


def load_scene(name_or_path: str | Path) -> SceneSpec:
    path = resolve("scenes", name_or_path)
    f = _Fields(str(path), _read_json(path))
    raw_bounds = f.get("bounds")
    if not isinstance(raw_bounds, list) or len(raw_bounds) != 2:
        f.fail("bounds", "expected [[xmin, ymin], [xmax, ymax]]")
    lo, hi = (f.vector(f"bounds[{i}]", v, 2) for i, v in enumerate(raw_bounds))
    if not (lo[0] < hi[0] and lo[1] < hi[1]):
        f.fail("bounds", "expected xmin < xmax and ymin < ymax")
    area = shapely.box(lo[0], lo[1], hi[0], hi[1])
    walls = tuple(f.polygon(f"walls[{i}]", w, counter_clockwise=False) for i, w in enumerate(f.array("walls")))
    wall_union = shapely.union_all([Polygon(w) for w in walls]) if walls else Polygon()
    for i, w in enumerate(walls):
        if not area.buffer(1e-6).contains(Polygon(w)):
            f.fail(f"walls[{i}]", "wall lies outside the bounds")

    rooms = []
    for i, item in enumerate(f.array("rooms")):
        r = f.sub("rooms", item, i)
        room = Room(r.string("id"), r.polygon("polygon", r.get("polygon")), r.vector("centre", r.get("centre"), 2), r.string("side"))
        if not room.shape.contains(Point(room.centre)):
            r.fail("centre", "room centre lies outside the room polygon")
        if any(room.id == other.id for other in rooms):
            r.fail("id", f"duplicate room id {room.id!r}")
        rooms.append(room)

    passages = []
    for i, item in enumerate(f.array("passages", [])):
        p = f.sub("passages", item, i)
        passages.append(Passage(p.string("id"), p.polygon("polygon", p.get("polygon"))))

    tables = []
    for i, item in enumerate(f.array("tables")):
        t = f.sub("tables", item, i)
        size = t.vector("size", t.get("size"), 2)
        if min(size) <= 0:
            t.fail("size", f"table sides must be positive, got {list(size)}")
        table = Table(t.vector("centre", t.get("centre"), 2), t.number("yaw", 0.0), size, t.number("height", positive=True))
        if not area.contains(table.shape):
            t.fail("centre", "table lies (partly) outside the bounds")
        if table.shape.intersects(wall_union):
            t.fail("centre", "table overlaps a wall")
        if any(table.shape.intersects(other.shape) for other in tables):
            t.fail("centre", "table overlaps another table")
        tables.append(table)
    if not tables:
        f.fail("tables", "a scene needs at least one table")

    raw_parking = f.array("parking")
    if len(raw_parking) != 2:
        f.fail("parking", "expected two robot poses [x, y, yaw]")
    parking = tuple(f.vector(f"parking[{i}]", p, 3) for i, p in enumerate(raw_parking))

    scene = SceneSpec(
        f.string("name", path.stem), (lo, hi), f.number("wall_height", 1.0, positive=True), walls,
        tuple(rooms), tuple(passages), tuple(tables), parking, f.integer("orientations", 24), str(path),
    )  # fmt: skip
    for i, table in enumerate(tables):
        room = scene.room_of(table.centre)
        if room is None:
            f.fail(f"tables[{i}].centre", "table is in no room, so it has no side of the corridor")
        occupied = {scene.room_of(t.centre).id for t in tables if scene.room_of(t.centre)}
        if not any(r.side != room.side and r.id not in occupied for r in rooms):
            f.fail(f"tables[{i}]", f"no free room on the other side of the corridor from room {room.id!r}")
    return scene
