"""`cograsp procedural`: write generated scenes, objects and their split into a folder.

Scene k is of family `families[k % len]`, object k of shape `shapes[k % len]`; each is
drawn from the seed sequence (seed, kind, k, attempt) and kept at the first attempt whose
spec validates (specs.py) and, for a scene, is traversable by the check object on some
table (reachability.py); objects must also have a pair of handles whose grasps hold
(statics.py). The split (docs/FORMATS.md) is every scene x object x table x yaw, one
group per scene, and records the generator's version and parameters. Everything is
written into a staging folder beside the output that replaces it only when complete, so
an interrupted run leaves nothing behind, and the same arguments give the same files
and the same split hash on any machine.
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

from cograsp_ms.errors import InputError
from cograsp_ms.planning.statics import can_hold
from cograsp_ms.procedural.floor_plans import FAMILIES, SceneRanges, floor_plan
from cograsp_ms.procedural.objects import SHAPES, ObjectRanges, random_object
from cograsp_ms.procedural.reachability import reachable_table
from cograsp_ms.specs import SpecError, load_object, load_scene
from cograsp_ms.writing import remove_stale, staging_prefix, umask

GENERATOR_VERSION = 1
"""Bumped whenever the same parameters would draw different files."""
ATTEMPTS = 20
"""Draws per scene or object before the generator gives up on it (an error naming it)."""
ORIENTATIONS = 24


@dataclass(frozen=True)
class Generation:
    """What a procedural split is made from: the counts, seed, families and ranges."""

    scenes: int
    objects: int
    seed: int = 0
    families: tuple[str, ...] = FAMILIES
    shapes: tuple[str, ...] = SHAPES
    yaws: int = 4
    """Yaws per (scene, object, table), evenly spaced over the 24-yaw grid."""
    check_object: str = "long_bar"
    """The object (shipped name or path) every scene must be traversable with."""
    scene_ranges: SceneRanges = field(default_factory=SceneRanges)
    object_ranges: ObjectRanges = field(default_factory=ObjectRanges)

    def __post_init__(self):
        unknown = [f for f in self.families if f not in FAMILIES] + [s for s in self.shapes if s not in SHAPES]
        if unknown:
            raise InputError(f"--families/--shapes: unknown {unknown[0]!r} (families: {', '.join(FAMILIES)}; shapes: {', '.join(SHAPES)})")
        if not self.families or not self.shapes:
            raise InputError("--families/--shapes: expected at least one of each")
        if not 1 <= self.yaws <= ORIENTATIONS:
            raise InputError(f"--yaws: expected 1 to {ORIENTATIONS}, got {self.yaws}")

    def yaw_indices(self) -> list[int]:
        return sorted({round(k * ORIENTATIONS / self.yaws) % ORIENTATIONS for k in range(self.yaws)})

    def record(self) -> dict:
        return {"version": GENERATOR_VERSION, **asdict(self)}


def _dump(path: Path, spec: dict) -> None:
    path.write_text(json.dumps(spec, indent=1) + "\n", encoding="utf-8")


def _object(gen: Generation, k: int, folder: Path) -> Path:
    shape = gen.shapes[k % len(gen.shapes)]
    path = folder / f"{shape}_{k:03d}.json"
    for attempt in range(ATTEMPTS):
        _dump(path, random_object(shape, path.stem, [gen.seed, 1, k, attempt], gen.object_ranges))
        try:
            spec = load_object(path)
        except SpecError:
            continue
        if any(can_hold(spec, a, b) for a, b in itertools.combinations(range(len(spec.handles)), 2)):
            return path
    raise InputError(f"procedural: object {k} ({shape}): no valid draw in {ATTEMPTS} attempts; widen --object ranges")


def _scene(gen: Generation, k: int, folder: Path) -> tuple[Path, dict]:
    family = gen.families[k % len(gen.families)]
    path = folder / f"{family}_{k:03d}.json"
    for attempt in range(ATTEMPTS):
        _dump(path, floor_plan(family, path.stem, [gen.seed, 0, k, attempt], gen.scene_ranges))
        try:
            spec = load_scene(path)
        except SpecError:
            continue
        found = reachable_table(str(path), gen.check_object, len(spec.tables))
        if found is not None:
            return path, {"scene": path.stem, "family": family, "attempt": attempt, "table": found[0], "pair": list(found[1])}
    raise InputError(f"procedural: scene {k} ({family}): no traversable draw in {ATTEMPTS} attempts")


def write_procedural(gen: Generation, out: str | Path, progress=None) -> dict:
    """Write `out`/scenes, `out`/objects and `out`/split.json; returns a summary with the
    split's path, size and hash, and each scene's reachability witness. `progress`: a
    bar (tqdm-like) advanced once per scene."""
    from cograsp_ms.dataset.splits import load_split

    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise InputError(f"--out {out}: exists and is not an empty folder (a procedural split is written whole)")
    out.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(out, "staging")
    staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=staging_prefix(out, "staging")))
    try:
        (staging / "scenes").mkdir()
        (staging / "objects").mkdir()
        objects = [_object(gen, k, staging / "objects") for k in range(gen.objects)]
        if progress is not None:
            progress.reset(total=gen.scenes)
        scenes, witnesses = [], []
        for k in range(gen.scenes):
            path, witness = _scene(gen, k, staging / "scenes")
            scenes.append(path)
            witnesses.append(witness)
            if progress is not None:
                progress.update(1)
        split = {
            "name": out.name,
            "description": f"{gen.scenes} procedural scenes x {gen.objects} procedural objects x every table x {gen.yaws} yaws (cograsp procedural).",
            "generator": gen.record(),
            "groups": [
                {
                    "scenes": [f"scenes/{p.name}"],
                    "objects": [f"objects/{o.name}" for o in objects],
                    "tables": "all",
                    "yaws": ORIENTATIONS,
                    "yaw_indices": gen.yaw_indices(),
                }
                for p in scenes
            ],
        }
        _dump(staging / "split.json", split)
        loaded = load_split(staging / "split.json")  # every scenario validated before the folder appears
        os.chmod(staging, 0o777 & ~umask())
        if out.exists():
            out.rmdir()
        os.replace(staging, out)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    return {"out": str(out), "split": str(out / "split.json"), "scenarios": len(loaded.scenarios), "split_sha256": loaded.sha256, "scenes": witnesses}
