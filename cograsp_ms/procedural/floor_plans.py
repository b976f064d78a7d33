"""Seeded floor plans of several families, as ordinary scene spec dictionaries.

A plan is built from free rectangles (rooms, corridors, and door openings that bridge
the wall between two of them); the walls are everything else inside the map, cut into
rectangles on the grid of the free rectangles' edges (so a wall is a simple polygon of
any thickness, with no holes). Clutter (columns, boxes along a wall) is added as further
walls: obstacles for the object and the bases alike. Tables stand in the start room,
along a wall or in the open, with a disc about their centre clear of walls and clutter
(an object up to `OBJECT_RADIUS` turns on them freely); the goal is a free room on the
other side, and the robots park in it. Whether a plan can be traversed at all is the
planner's question (procedural/reachability.py), not this module's.

Families (`FAMILIES`):
- `straight`: rooms across one corridor (the training scenes' kind), one to three doors
  from the start room;
- `l_turn`: a corridor that leaves the start room, turns once and ends at the goal
  room's door (the door at the end of the turn);
- `t_junction`: a stem corridor meeting a cross corridor, with a room at each end of the
  cross bar above it (the nearer one is the goal);
- `multi_door`: start and goal room side by side, one to three doors in the shared wall.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from cograsp_ms import robot_model

FAMILIES = ("straight", "l_turn", "t_junction", "multi_door")
OUTER_WALL = 0.15
"""Thickness of the map's outer walls (m), as in the shipped scenes."""
OBJECT_RADIUS = 0.85
"""Largest distance of any point of an object that stands on a table from its centre
(procedural/objects.py keeps within it): the disc a table keeps clear."""
TABLE_HEIGHT = 0.28
GOAL_CLEAR = 1.0
"""Clutter keeps this far from a room's centre (the goal point) and from every door (m)."""


@dataclass(frozen=True)
class SceneRanges:
    """The ranges a floor plan's dimensions are drawn from (uniformly, metres)."""

    door_width: tuple[float, float] = (0.65, 1.2)
    wall_thickness: tuple[float, float] = (0.1, 0.4)
    corridor_width: tuple[float, float] = (0.9, 1.6)
    room_side: tuple[float, float] = (3.6, 5.0)
    corridor_length: tuple[float, float] = (2.0, 4.0)
    doors: tuple[int, int] = (1, 3)
    """Doors out of the start room (`straight`, `multi_door`), inclusive."""
    tables: tuple[int, int] = (1, 3)
    clutter: tuple[int, int] = (0, 3)
    """Columns and boxes in the rooms, inclusive."""


class _Plan:
    """Free rectangles, clutter, rooms and doors of one floor plan being drawn."""

    def __init__(self, rng: np.random.Generator, ranges: SceneRanges):
        self.rng, self.ranges = rng, ranges
        self.free: list[tuple[float, float, float, float]] = []
        self.clutter: list[tuple[float, float, float, float]] = []
        self.rooms: list[dict] = []
        self.doors: list[dict] = []

    def uniform(self, bounds) -> float:
        return float(self.rng.uniform(*bounds))

    def count(self, bounds) -> int:
        return int(self.rng.integers(bounds[0], bounds[1] + 1))

    def room(self, name: str, side: str, x0: float, y0: float, x1: float, y1: float) -> None:
        self.free.append((x0, y0, x1, y1))
        self.rooms.append({"id": name, "rect": (x0, y0, x1, y1), "side": side})

    def door(self, name: str, x0: float, y0: float, x1: float, y1: float) -> None:
        self.free.append((x0, y0, x1, y1))
        self.doors.append({"id": name, "rect": (x0, y0, x1, y1)})

    def doors_along(self, name: str, lo: float, hi: float, count: int, wall: tuple[float, float], horizontal: bool) -> None:
        """`count` doors of drawn widths spread over [lo, hi] along a wall spanning `wall`
        across (its two faces): each in its own equal slot of that span, so none overlap."""
        slot = (hi - lo) / count
        for k in range(count):
            width = min(self.uniform(self.ranges.door_width), slot - 0.1)
            start = lo + k * slot + self.uniform((0.05, slot - width - 0.05))
            if horizontal:
                self.door(f"{name}_{k}", start, wall[0], start + width, wall[1])
            else:
                self.door(f"{name}_{k}", wall[0], start, wall[1], start + width)


def _straight(p: _Plan) -> None:
    r, o = p.ranges, OUTER_WALL
    ws, hs, wg, hg = (p.uniform(r.room_side) for _ in range(4))
    t1, t2, wc = p.uniform(r.wall_thickness), p.uniform(r.wall_thickness), p.uniform(r.corridor_width)
    shift = p.uniform((0.0, 2.5))  # the goal room sits along the corridor from the start room
    width = max(ws, shift + wg)
    p.room("start", "start", o, o, o + ws, o + hs)
    y_corridor = o + hs + t1
    p.free.append((o, y_corridor, o + width, y_corridor + wc))
    y_goal = y_corridor + wc + t2
    p.room("goal", "goal", o + shift, y_goal, o + shift + wg, y_goal + hg)
    p.doors_along("door_start", o, o + ws, p.count(r.doors), (o + hs, y_corridor), horizontal=True)
    p.doors_along("door_goal", o + shift, o + shift + wg, 1, (y_corridor + wc, y_goal), horizontal=True)


def _l_turn(p: _Plan) -> None:
    r, o = p.ranges, OUTER_WALL
    ws, hs, hg = p.uniform(r.room_side), p.uniform(r.room_side), p.uniform(r.room_side)
    t1, t2, wc = p.uniform(r.wall_thickness), p.uniform(r.wall_thickness), p.uniform(r.corridor_width)
    run_up, run_across = p.uniform(r.corridor_length), p.uniform(r.corridor_length)
    p.room("start", "start", o, o, o + ws, o + hs)
    x_corridor = o + p.uniform((0.3, ws - wc - 0.3))
    y_turn = o + hs + t1 + run_up  # top of the vertical run
    p.free.append((x_corridor, o + hs + t1, x_corridor + wc, y_turn))
    x_end = max(x_corridor + wc + run_across, o + ws + 0.5)
    p.free.append((x_corridor, y_turn - wc, x_end, y_turn))
    goal_x = x_end + t2
    p.room("goal", "goal", goal_x, o, goal_x + p.uniform(r.room_side), max(y_turn, o + hg))
    width = min(p.uniform(r.door_width), wc)
    p.door("door_start", x_corridor + (wc - width) / 2, o + hs, x_corridor + (wc + width) / 2, o + hs + t1)
    p.door("door_goal", x_end, y_turn - (wc + width) / 2, goal_x, y_turn - (wc - width) / 2)


def _t_junction(p: _Plan) -> None:
    r, o = p.ranges, OUTER_WALL
    ws, hs = p.uniform(r.room_side), p.uniform(r.room_side)
    t1, t2, wc = p.uniform(r.wall_thickness), p.uniform(r.wall_thickness), p.uniform(r.corridor_width)
    arm, stem = p.uniform(r.corridor_length), p.uniform(r.corridor_length)
    x_start = o + arm
    p.room("start", "start", x_start, o, x_start + ws, o + hs)
    x_stem = x_start + p.uniform((0.3, ws - wc - 0.3))
    y_cross = o + hs + t1 + stem
    p.free.append((x_stem, o + hs + t1, x_stem + wc, y_cross))
    x_right = x_start + ws + arm
    p.free.append((o, y_cross, x_right, y_cross + wc))
    width = min(p.uniform(r.door_width), wc)
    p.door("door_start", x_stem + (wc - width) / 2, o + hs, x_stem + (wc + width) / 2, o + hs + t1)
    y_rooms = y_cross + wc + t2
    height = p.uniform(r.room_side)
    split = x_stem + wc / 2 + p.uniform((-1.0, 1.0))  # the two rooms meet above the junction, give or take
    for name, lo, hi in (("west", o, split - t2 / 2), ("east", split + t2 / 2, x_right)):
        p.room(name, "goal", lo, y_rooms, hi, y_rooms + height)
        p.doors_along(f"door_{name}", lo + 0.3, hi - 0.3, 1, (y_cross + wc, y_rooms), horizontal=True)


def _multi_door(p: _Plan) -> None:
    r, o = p.ranges, OUTER_WALL
    ws, hs, wg = p.uniform(r.room_side), p.uniform(r.room_side), p.uniform(r.room_side)
    t = p.uniform(r.wall_thickness)
    p.room("start", "start", o, o, o + ws, o + hs)
    p.room("goal", "goal", o + ws + t, o, o + ws + t + wg, o + hs)
    p.doors_along("door", o, o + hs, p.count(r.doors), (o + ws, o + ws + t), horizontal=False)


_BUILDERS = {"straight": _straight, "l_turn": _l_turn, "t_junction": _t_junction, "multi_door": _multi_door}


def _walls(free: list, width: float, height: float) -> list[tuple[float, float, float, float]]:
    """The map [0, width] x [0, height] less the free rectangles, as rectangles: the grid of
    every free rectangle's edges, its covered cells merged into maximal runs along x, runs
    of equal extent in consecutive rows merged along y."""
    xs = sorted({0.0, width, *(v for f in free for v in (f[0], f[2]))})
    ys = sorted({0.0, height, *(v for f in free for v in (f[1], f[3]))})
    cx, cy = (np.array(xs[:-1]) + xs[1:]) / 2, (np.array(ys[:-1]) + ys[1:]) / 2
    covered = np.ones((len(cy), len(cx)), dtype=bool)
    for x0, y0, x1, y1 in free:
        covered[np.ix_((cy > y0) & (cy < y1), (cx > x0) & (cx < x1))] = False
    open_runs: dict[tuple[int, int], int] = {}  # (first, last column) of a run -> its first row
    out = []
    for row in range(len(cy) + 1):
        runs = set()
        if row < len(cy):
            cols = np.flatnonzero(covered[row])
            for run in np.split(cols, np.flatnonzero(np.diff(cols) > 1) + 1) if len(cols) else []:
                runs.add((int(run[0]), int(run[-1])))
        for run in list(open_runs):
            if run not in runs:
                out.append((xs[run[0]], ys[open_runs.pop(run)], xs[run[1] + 1], ys[row]))
        for run in runs - set(open_runs):
            open_runs[run] = row
    return out


def _rect(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def _tables(p: _Plan, room: tuple, taken) -> list[dict]:
    """Tables in the start room: each along a wall (its long side a drawn gap from it) or
    in the open, its OBJECT_RADIUS disc inside the room and a base's width from the others."""
    x0, y0, x1, y1 = room
    tables, blocked = [], taken
    for _ in range(p.count(p.ranges.tables)):
        for _attempt in range(50):
            yaw = float(p.rng.choice([0.0, math.pi / 2]))
            margin = OBJECT_RADIUS + 0.05
            if p.rng.random() < 0.5:  # along a wall: as close as the object's disc allows
                side = int(p.rng.integers(4))
                along = p.uniform((0.0, 1.0))
                cx = x0 + margin if side == 0 else x1 - margin if side == 1 else x0 + margin + along * max(x1 - x0 - 2 * margin, 0)
                cy = y0 + margin if side == 2 else y1 - margin if side == 3 else y0 + margin + along * max(y1 - y0 - 2 * margin, 0)
            else:
                cx, cy = p.uniform((x0 + margin, max(x1 - margin, x0 + margin))), p.uniform((y0 + margin, max(y1 - margin, y0 + margin)))
            disc = shapely.Point(cx, cy).buffer(OBJECT_RADIUS)
            if not shapely.box(*room).contains(disc) or disc.distance(blocked) < robot_model.FOOTPRINT[1]:
                continue
            tables.append({"centre": [cx, cy], "yaw": yaw, "size": [0.8, 0.6], "height": TABLE_HEIGHT})
            blocked = shapely.union(blocked, disc)
            break
    return tables


def _clutter(p: _Plan, keep_clear) -> None:
    """Columns (0.2-0.4 m) and boxes (0.4-0.8 m by 0.3-0.5 m, against a wall) in the rooms,
    clear of `keep_clear` (tables' discs, doors, goal points, parking)."""
    for _ in range(p.count(p.ranges.clutter)):
        x0, y0, x1, y1 = p.rooms[int(p.rng.integers(len(p.rooms)))]["rect"]
        for _attempt in range(30):
            if p.rng.random() < 0.5:
                w = h = p.uniform((0.2, 0.4))
                cx, cy = p.uniform((x0 + w, x1 - w)), p.uniform((y0 + h, y1 - h))
            else:
                w, h = p.uniform((0.4, 0.8)), p.uniform((0.3, 0.5))
                if p.rng.random() < 0.5:
                    w, h = h, w
                side = int(p.rng.integers(4))
                cx = x0 + w / 2 if side == 0 else x1 - w / 2 if side == 1 else p.uniform((x0 + w, x1 - w))
                cy = y0 + h / 2 if side == 2 else y1 - h / 2 if side == 3 else p.uniform((y0 + h, y1 - h))
            box = (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
            if not shapely.box(*box).intersects(keep_clear):
                p.clutter.append(box)
                keep_clear = shapely.union(keep_clear, shapely.box(*box).buffer(0.5))
                break


def floor_plan(family: str, name: str, seed, ranges: SceneRanges = SceneRanges()) -> dict:
    """A scene spec dictionary (docs/FORMATS.md) of `family`, drawn from `seed` (anything
    numpy's default_rng takes); the same seed gives the same plan."""
    if family not in _BUILDERS:
        raise ValueError(f"unknown floor plan family {family!r} (known: {', '.join(FAMILIES)})")
    p = _Plan(np.random.default_rng(seed), ranges)
    _BUILDERS[family](p)
    width = max(f[2] for f in p.free) + OUTER_WALL
    height = max(f[3] for f in p.free) + OUTER_WALL
    start = next(r for r in p.rooms if r["side"] == "start")
    tables = _tables(p, start["rect"], shapely.union_all([shapely.box(*d["rect"]).buffer(0.6) for d in p.doors]))
    goal_rooms = [r for r in p.rooms if r["side"] == "goal"]
    parking = _parking(goal_rooms[-1]["rect"])
    keep_clear = shapely.union_all(
        [shapely.Point(t["centre"]).buffer(OBJECT_RADIUS + 0.45) for t in tables]
        + [shapely.box(*d["rect"]).buffer(GOAL_CLEAR) for d in p.doors]
        + [shapely.Point(_centre(r["rect"])).buffer(GOAL_CLEAR) for r in p.rooms]
        + [robot_model.footprint_polygon(pose).buffer(0.3) for pose in parking]
    )
    _clutter(p, keep_clear)
    walls = _walls(p.free, width, height) + p.clutter
    return {
        "name": name,
        "bounds": [[0.0, 0.0], [_mm(width), _mm(height)]],
        "wall_height": 0.7,
        "walls": [_mm(_rect(*w)) for w in walls],
        "rooms": [{"id": r["id"], "polygon": _mm(_rect(*r["rect"])), "centre": _mm(list(_centre(r["rect"]))), "side": r["side"]} for r in p.rooms],
        "passages": [{"id": d["id"], "polygon": _mm(_rect(*d["rect"]))} for d in p.doors],
        "tables": _mm(tables),
        "parking": _mm(parking),
        "orientations": 24,
    }


def _centre(rect) -> tuple[float, float]:
    return ((rect[0] + rect[2]) / 2, (rect[1] + rect[3]) / 2)


def _parking(rect) -> list[list[float]]:
    """Two robot poses in a goal room, in its lower corners facing in (robots start there
    when no grasp pair is given)."""
    x0, y0, x1, _ = rect
    half = robot_model.FOOTPRINT[0] / 2 + 0.1
    return [[x0 + half, y0 + half, 0.0], [x1 - half, y0 + half, math.pi]]


def _mm(value):
    """Numbers rounded to the millimetre (a tenth of it), so files read back to the same plan."""
    if isinstance(value, dict):
        return {k: _mm(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_mm(v) for v in value]
    return round(float(value), 4) if isinstance(value, float) else value
