"""The physical identity of a dataset's scenarios: what twins share (symmetry.py).

Read from the attributes every record carries (scene and object file hashes, table, yaw),
so it holds whatever the files are called or where they lie; the object's symmetry comes
from its spec.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py

from cograsp_ms.errors import InputError
from cograsp_ms.provenance import file_sha256
from cograsp_ms.specs import SpecError, load_object
from cograsp_ms.symmetry import period, physical_yaw


@dataclass(frozen=True)
class Identity:
    """What makes a scenario physically what it is (file hashes, not names or paths)."""

    scene: str
    object: str
    table: int
    yaw: float
    period: float

    @property
    def placement(self) -> tuple[str, str, int]:
        return (self.scene, self.object, self.table)

    @property
    def physical(self) -> tuple[str, str, int, float]:
        """Equal for twins."""
        return (*self.placement, round(physical_yaw(self.yaw, self.period), 6))

    def to_list(self) -> list:
        return [self.scene, self.object, self.table, self.yaw, self.period]

    @classmethod
    def from_list(cls, values) -> Identity:
        scene, obj, table, yaw, turn = values
        return cls(str(scene), str(obj), int(table), float(yaw), float(turn))


def dataset_identities(path: str | Path) -> list[Identity]:
    """Identity of every scenario of a dataset file, in file order. The object's symmetry
    comes from its spec: the file recorded in the dataset, or the shipped spec of that name,
    whichever has the recorded content hash."""
    periods: dict[str, float] = {}
    out = []
    with h5py.File(path, "r") as f:
        for name in sorted(f["scenarios"]):
            a = f["scenarios"][name].attrs
            sha = str(a["object_sha256"])
            if sha not in periods:
                periods[sha] = period(_object_spec(path, a, sha))
            out.append(Identity(str(a["scene_sha256"]), sha, int(a["table"]), float(a["yaw_rad"]), periods[sha]))
    return out


def _object_spec(path, attrs, sha: str):
    for source in (str(attrs["object_file"]), str(attrs["object"])):
        try:
            spec = load_object(source)
        except SpecError:
            continue
        if file_sha256(spec.source) == sha:
            return spec
    raise InputError(
        f"{path}: the object spec of scenario {attrs['key']} ({attrs['object_file']}, sha256 {sha[:12]}…) is not on this "
        "machine, so its symmetry, and the twins of its scenarios, cannot be known"
    )


def distinct_physical(identities: list[Identity]) -> int:
    """How many physically different scenarios the list holds (twins count once)."""
    return len({i.physical for i in identities})


def split_identities(split) -> list[Identity]:
    """Identity of every scenario of a loaded split (splits.Split), in split order: what the
    dataset generated from it will record."""
    hashes: dict[str, str] = {}
    periods: dict[str, float] = {}
    out = []
    for s in split.scenarios:
        for path in (s.scene, s.object):
            if path not in hashes:
                hashes[path] = file_sha256(path)
        if s.object not in periods:
            periods[s.object] = period(load_object(s.object))
        out.append(Identity(hashes[s.scene], hashes[s.object], s.table, s.yaw, periods[s.object]))
    return out
