"""The dataset file (HDF5, schema in docs/FORMATS.md) and the journal that makes a long
generation survive a kill.

HDF5 is not crash-safe: a process killed mid-write can leave the whole file unreadable.
So a run never writes the file in place. Each finished scenario goes into a journal
folder beside it (`FILE.partial/`, one `.npz` per scenario, each written to a temporary
name and renamed, so it is whole or absent) next to `run.json`, the run's identity. A run
started again with the same command skips what the journal holds; once every scenario is
in, the HDF5 file is assembled atomically and the journal removed. The content hash runs
over the records in split order, so it is the same for any worker count, backend,
completion order or number of interruptions.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import h5py
import numpy as np

from cograsp_ms.reasons import Reason
from cograsp_ms.specs import SpecError
from cograsp_ms.writing import atomic_output, write_json_atomic

SCHEMA_VERSION = 1
ARRAYS = ("map", "V", "G", "handle", "candidates_world", "S", "reason")
"""Per-scenario datasets, in the order the content hash reads them (less candidates_world,
which is G in world coordinates)."""
HASHED = ("map", "G", "handle", "S", "reason")
COMPRESSED = ("map", "S", "reason")
TEAM_ARRAYS = ("triples", "triple_reason")
"""A three-robot dataset's per-scenario datasets beside those: the labelled triples (n, 3)
and their reason codes (n,); hashed after the others, so a pair dataset's hash is as before."""


def content_sha256(records) -> str:
    """Hash over maps, candidates and labels of records given in split order."""
    digest = hashlib.sha256()
    for record in records:
        _update(digest, record)
    return digest.hexdigest()


def _teams(record) -> tuple[str, ...]:
    """TEAM_ARRAYS where a record (or an HDF5 group, or an npz) has them, else none."""
    return TEAM_ARRAYS if TEAM_ARRAYS[0] in record else ()


def _stored(record: dict) -> tuple[str, ...]:
    """The arrays of a record: ARRAYS, and TEAM_ARRAYS where it has them."""
    return ARRAYS + _teams(record)


def _update(digest, record: dict) -> None:
    for name in HASHED + _teams(record):
        array = np.ascontiguousarray(record[name])
        digest.update(f"{name}{array.dtype.str}{array.shape}".encode())
        digest.update(array.tobytes())


class Journal:
    """The folder of finished scenarios of one run."""

    def __init__(self, out: Path, identity: dict):
        self.out, self.identity = Path(out), identity
        self.folder = self.out.with_name(self.out.name + ".partial")

    def open(self, overwrite: bool) -> set[int]:
        """Indices already done; a journal of another run is an error unless `overwrite`."""
        open_run_folder(self.folder, self.identity, overwrite)
        for leftover in self.folder.glob(".*"):
            leftover.unlink()  # temporary files of a killed write
        return {int(p.stem) for p in self.folder.glob("*.npz")}

    def add(self, index: int, record: dict, attrs: dict) -> None:
        path = self.folder / f"{index:06d}.npz"
        with atomic_output(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, **{k: record[k] for k in _stored(record)}, attrs=np.array(json.dumps(attrs)))

    def load(self, index: int) -> tuple[dict, dict]:
        with np.load(self.folder / f"{index:06d}.npz") as data:
            record = {k: data[k] for k in ARRAYS + _teams(data)}
            return record, json.loads(str(data["attrs"]))

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)


def assemble(journal: Journal, count: int, file_attrs: dict) -> str:
    """Write the HDF5 file from a complete journal, atomically; returns the content hash."""
    digest = hashlib.sha256()
    with atomic_output(journal.out) as tmp:
        with h5py.File(tmp, "w", track_order=True) as f:
            group = f.create_group("scenarios", track_order=True)
            for i in range(count):
                record, attrs = journal.load(i)
                _update(digest, record)
                g = group.create_group(f"{i:06d}")
                for name in _stored(record):
                    options = dict(compression="gzip", compression_opts=4, shuffle=True) if name in COMPRESSED + TEAM_ARRAYS else {}
                    g.create_dataset(name, data=record[name], track_times=False, **options)
                for key, value in attrs.items():
                    g.attrs[key] = value
                g.attrs["sha256"] = content_sha256([record])
            write_file_attrs(f, {**file_attrs, "content_sha256": digest.hexdigest(), "scenarios": count})
    return digest.hexdigest()


def write_file_attrs(f, attrs: dict) -> None:
    """A dataset's file attributes: strings and numbers as they are, anything else as JSON."""
    for key, value in attrs.items():
        f.attrs[key] = value if isinstance(value, (str, int, float, np.integer, np.floating)) else json.dumps(value)


def read_attrs(path: Path, remedy: str = "") -> dict:
    """The file attributes of a dataset, or a SpecError saying it is not one (`remedy`, e.g.
    "; use --overwrite to replace it", for the commands that can)."""
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    except (OSError, ValueError) as err:
        where = (
            "a folder, not a dataset file"
            if Path(path).is_dir()
            else "file not found"
            if not Path(path).exists()
            else " ".join(str(err).split())[:160]
        )
        raise SpecError(f"{path}: not a readable CoGrasp-MS dataset ({where}){remedy}") from None
    if attrs.get("format") != "cograsp-ms-dataset":
        raise SpecError(f"{path}: not a CoGrasp-MS dataset (no 'format' attribute){remedy}")
    for key in ("content_sha256", "scenarios", "reason_names", "planner_config"):
        if key not in attrs:
            raise SpecError(f"{path}: damaged dataset: no {key!r} attribute{remedy}")
    return attrs


def verify(path: Path) -> str:
    """The dataset's content_sha256 after checking that its scenario groups hash to it (and
    each to its own `sha256`, where the file has them): a SpecError naming the file and the
    first damaged or missing group otherwise. Reads every record once."""
    attrs = read_attrs(path)
    digest = hashlib.sha256()
    try:
        with h5py.File(path, "r") as f:
            if "scenarios" not in f:
                raise SpecError(f"{path}: damaged dataset: no scenarios group (only its attributes)")
            group, count = f["scenarios"], int(attrs.get("scenarios", -1))
            names = sorted(group)
            if names != [f"{i:06d}" for i in range(count)]:
                missing = sorted(set(f"{i:06d}" for i in range(max(count, 0))) - set(names))
                what = f"scenario group {missing[0]} is missing" if missing else f"{len(names)} scenario groups, not the {count} it records"
                raise SpecError(f"{path}: damaged dataset: {what}")
            for name in names:
                record = _read_group(path, group, name)
                _update(digest, record)
                stored = group[name].attrs.get("sha256")
                if stored is not None and stored != content_sha256([record]):
                    raise SpecError(f"{path}: damaged dataset: scenario group {name} does not match its checksum")
    except OSError as err:
        raise SpecError(f"{path}: damaged dataset: {' '.join(str(err).split())[:160]}") from None
    if digest.hexdigest() != attrs.get("content_sha256"):
        raise SpecError(f"{path}: damaged dataset: its records do not hash to its content_sha256")
    return str(attrs["content_sha256"])


def _read_group(path: Path, group, name: str) -> dict:
    try:
        return {k: group[name][k][()] for k in HASHED + _teams(group[name])}
    except (KeyError, OSError, ValueError) as err:
        raise SpecError(f"{path}: damaged dataset: scenario group {name} cannot be read ({type(err).__name__})") from None


def reason_names() -> list[str]:
    """Reason code -> name, stored with every file so a reader needs no code to decode."""
    return [str(r) for r in Reason]


def open_run_folder(folder: Path, identity: dict, overwrite: bool) -> None:
    """Start or continue the journal folder of a resumable run (datasets, demonstrations):
    its run.json must name the same settings, unless `overwrite` starts it afresh."""
    run = folder / "run.json"
    if folder.exists() and not overwrite:
        try:
            theirs = json.loads(run.read_text())
        except (OSError, ValueError):
            theirs = None
        if theirs != identity:
            raise SpecError(
                f"{folder}: an unfinished run with other settings ({settings_difference(theirs, identity)}); rerun its command, or pass --overwrite"
            )
    elif folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_json_atomic(run, identity)


def settings_difference(theirs, ours: dict) -> str:
    """Which settings of an unfinished or finished run differ from ours, for the error that
    refuses to mix them (datasets and demonstrations alike)."""
    if not isinstance(theirs, dict):
        return "no readable run.json"
    keys = [k for k in ours if theirs.get(k) != ours[k]] + [k for k in theirs if k not in ours]
    return "differs in " + ", ".join(keys) if keys else "same"
