"""Split files: which scenarios a dataset (or an evaluation) covers.

A split is a JSON file (docs/FORMATS.md) of groups, each a product of scenes x objects x
tables x yaws, expanded in that order, so a split names its scenarios in one fixed order
that every worker count, backend and resumed run agrees on. Spec paths in a split are
relative to the split file; bare names are shipped specs. Every scenario is validated
when the split loads, before any work starts.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from cograsp_ms.scenario import Scenario, yaw_grid
from cograsp_ms.specs import MAX_ORIENTATIONS, SpecError, _Fields, _read_json, load_object, load_scene, resolve

SPLIT_FIELDS = ("name", "description", "generator", "groups")
"""`generator`: what wrote a generated split (cograsp procedural: its version and parameters), kept for people."""
MAX_SCENARIOS = 100_000
"""Largest split (170 times `train`); a bigger study is several split files and datasets."""
GROUP_FIELDS = ("scenes", "objects", "tables", "yaws", "yaw_indices")


@dataclass(frozen=True)
class SplitScenario:
    """One scenario of a split: spec files (resolved), table, and a yaw from a grid."""

    scene: str
    object: str
    table: int
    yaw_index: int
    yaw_count: int

    @property
    def yaw(self) -> float:
        return float(yaw_grid(self.yaw_count)[self.yaw_index])

    def load(self) -> Scenario:
        return Scenario.load(self.scene, self.object, self.table, yaw_rad=self.yaw)

    def key(self) -> str:
        """A readable identity, e.g. 'train_a/long_bar/t2/y5of24'."""
        return f"{Path(self.scene).stem}/{Path(self.object).stem}/t{self.table}/y{self.yaw_index}of{self.yaw_count}"


@dataclass(frozen=True)
class Split:
    name: str
    source: str
    sha256: str
    """Hash of the expanded scenario list and of every spec file's content: two splits with
    the same hash describe the same scenarios exactly."""
    scenarios: tuple[SplitScenario, ...]


def load_split(name_or_path: str | Path) -> Split:
    path = resolve("splits", name_or_path)
    f = _Fields(str(path), _read_json(path), SPLIT_FIELDS)
    name = f.string("name", path.stem)
    groups = f.array("groups")
    if not groups:
        f.fail("groups", "a split needs at least one group")
    scenarios: list[SplitScenario] = []
    for i, raw in enumerate(groups):
        scenarios.extend(_expand(f.sub("groups", raw, GROUP_FIELDS, i), path.parent, len(scenarios)))
    return Split(name, str(path), _split_hash(scenarios), tuple(scenarios))


def _spec_path(g: _Fields, field: str, kind: str, value, folder: Path) -> str:
    if not isinstance(value, str) or not value:
        g.fail(field, f"expected a shipped {kind[:-1]} name or a .json path, got {value!r}")
    if value.endswith(".json"):
        return str((folder / value).resolve())
    try:
        return str(resolve(kind, value))
    except SpecError as err:
        g.fail(field, str(err))


def _expand(g: _Fields, folder: Path, before: int) -> list[SplitScenario]:
    """The group's scenarios, each valid. Validation costs per (scene, object, table) where
    no yaw can make a scenario invalid (Scenario.validate_every_yaw), else per scenario."""
    scenes = [_spec_path(g, f"scenes[{k}]", "scenes", v, folder) for k, v in enumerate(_names(g, "scenes"))]
    objects = [_spec_path(g, f"objects[{k}]", "objects", v, folder) for k, v in enumerate(_names(g, "objects"))]
    specs = {s: load_scene(s) for s in scenes}
    loaded_objects = {o: load_object(o) for o in objects}
    grids = {}
    for scene in scenes:
        count = specs[scene].orientations if g.get("yaws", "scene") == "scene" else g.integer("yaws", maximum=MAX_ORIENTATIONS)
        grids[scene] = (_tables(g, len(specs[scene].tables)), count, _yaw_indices(g, count))
    size = sum(len(grids[scene][0]) * len(grids[scene][2]) * len(objects) for scene in scenes)
    if before + size > MAX_SCENARIOS:
        g.fail("", f"{size} scenarios would make the split {before + size}, above the maximum of {MAX_SCENARIOS}; split it into several files")
    out = []
    for scene in scenes:
        tables, count, indices = grids[scene]
        for obj in objects:
            for table in tables:
                entries = [SplitScenario(scene, obj, table, k, count) for k in indices]
                _validate_placement(g, specs[scene], loaded_objects[obj], entries)
                out += entries
    return out


def _validate_placement(g: _Fields, scene, obj, entries: list[SplitScenario]) -> None:
    """Every scenario of one (scene, object, table): the first fully, the others only where
    some yaw could make one invalid (Scenario.validate_every_yaw)."""
    for n, entry in enumerate(entries):
        try:
            scenario = Scenario(scene, obj, entry.table, entry.yaw)
            if n == 0 and scenario.validate_every_yaw():
                return
            if n > 0:
                scenario.validate()
        except SpecError as err:
            g.fail("", f"scenario {entry.key()} is invalid: {err}")


def _names(g: _Fields, field: str) -> list:
    values = g.array(field)
    if not values:
        g.fail(field, "expected at least one name")
    return values


def _tables(g: _Fields, n_tables: int) -> list[int]:
    tables = g.get("tables", "all")
    if tables == "all":
        return list(range(n_tables))
    return _indices(g, "tables", tables, n_tables, 'expected "all" or a list of table indices')


def _yaw_indices(g: _Fields, count: int) -> list[int]:
    indices = g.get("yaw_indices", None)
    if indices is None:
        return list(range(count))
    return _indices(g, "yaw_indices", indices, count, f"expected a list of indices into the {count}-yaw grid")


def _indices(g: _Fields, field: str, values, count: int, expected: str) -> list[int]:
    """A non-empty list of integers in 0..count-1, or the error naming the culprit."""
    if not isinstance(values, list) or not values:
        g.fail(field, f"{expected}, got {values!r}")
    for k, value in enumerate(values):
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < count:
            g.fail(f"{field}[{k}]", f"expected an index in 0..{count - 1}, got {value!r}")
    return list(values)


def _split_hash(scenarios: list[SplitScenario]) -> str:
    files = sorted({s.scene for s in scenarios} | {s.object for s in scenarios})
    content = {f: hashlib.sha256(Path(f).read_bytes()).hexdigest() for f in files}
    listing = [[Path(s.scene).name, content[s.scene], Path(s.object).name, content[s.object], s.table, s.yaw_index, s.yaw_count] for s in scenarios]
    return hashlib.sha256(json.dumps(listing).encode()).hexdigest()
