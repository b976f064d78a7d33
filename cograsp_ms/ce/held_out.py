"""A trained model's own parts of its training dataset: which scenarios it trained on,
validated on and held out (stored in the checkpoint, protocols.py), and a part as a split
file, so `cograsp evaluate` can run the model's held-out scenarios in full physics.

The split file names each scenario by the scene and object the dataset recorded (a shipped
name where the shipped spec has the recorded content hash, else the recorded file, named
relative to the split file), so it describes exactly the scenarios the checkpoint held out,
or fails naming the spec that changed since.
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py

from cograsp_ms.ce.data import dataset_sha256, split_indices
from cograsp_ms.errors import InputError
from cograsp_ms.provenance import file_sha256
from cograsp_ms.specs import SpecError, resolve
from cograsp_ms.writing import write_json_atomic

PARTS = ("train", "val", "test")


def part_indices(data_path: str | Path, model_path: str | Path, checkpoint: dict, part: str, remedy: str = "") -> tuple[list[int], str]:
    """(dataset indices, protocol) of the checkpoint's `part` of the dataset it trained on;
    an InputError naming --data (and `remedy`) if `data_path` is another dataset."""
    if part not in PARTS:
        raise InputError(f"--part: expected one of {PARTS}, got {part!r}")
    if dataset_sha256(data_path) != checkpoint["data_sha256"]:
        raise InputError(f"--data {data_path}: not the dataset {model_path} was trained on, so it has no {part} part of that training{remedy}")
    return stored_part(data_path, checkpoint, part)


def stored_part(data_path: str | Path, checkpoint: dict, part: str) -> tuple[list[int], str]:
    """`part_indices` of a dataset already known to be the checkpoint's own."""
    stored = checkpoint.get("info", {}).get("split")
    if stored is not None:
        return stored[part], stored["protocol"]
    # a version-1 checkpoint: the paper's split, recomputed from its seed
    return split_indices(data_path, checkpoint["config"])[1][part], checkpoint["config"].protocol


def part_split(data_path: str | Path, model_path: str | Path, part: str) -> dict:
    """The split file (docs/FORMATS.md) of the model's `part`, scenarios in dataset order."""
    from cograsp_ms.ce.checkpoint import read_checkpoint

    indices, protocol = part_indices(data_path, model_path, read_checkpoint(model_path), part)
    if not indices:
        raise InputError(f"--part {part}: {model_path}'s split has no {part} scenarios, so there is no split file to write")
    groups: list[dict] = []
    previous = None
    with h5py.File(data_path, "r") as f:
        source = str(f.attrs.get("split_name", Path(data_path).stem))
        names = sorted(f["scenarios"])
        for k in indices:
            a = f["scenarios"][names[k]].attrs
            where = (_spec(a, "scene", "scenes", data_path), _spec(a, "object", "objects", data_path), int(a["table"]), int(a["yaw_count"]))
            if where != previous:  # consecutive yaws of one placement share a group
                groups.append({"scenes": [where[0]], "objects": [where[1]], "tables": [where[2]], "yaws": where[3], "yaw_indices": []})
                previous = where
            groups[-1]["yaw_indices"].append(int(a["yaw_index"]))
    return {
        "name": f"{source}_{protocol}_{part}",
        "description": (
            f"The {len(indices)} {part} scenarios of {source} under the {protocol} protocol, as {Path(model_path).name} "
            f"split them (cograsp held-out --data {data_path} --model {model_path} --part {part})."
        ),
        "groups": groups,
    }


def relative_to(split: dict, folder: Path) -> dict:
    """The split with its spec files named relative to `folder`, where it is written (a split
    resolves them from its own folder): a checkout copied or mounted elsewhere, another
    machine of a cluster included, reads it unchanged. Shipped names stay names."""

    def name(spec: str) -> str:
        return os.path.relpath(spec, folder) if Path(spec).is_absolute() else spec

    groups = [{**g, "scenes": [name(s) for s in g["scenes"]], "objects": [name(o) for o in g["objects"]]} for g in split["groups"]]
    return {**split, "groups": groups}


def _spec(attrs, field: str, kind: str, data_path) -> str:
    """The shipped name of the recorded spec where the shipped file has the recorded
    content, else the recorded file (absolute) if it still has it."""
    sha = str(attrs[f"{field}_sha256"])
    name, recorded = str(attrs[field]), Path(str(attrs[f"{field}_file"]))
    try:
        shipped = resolve(kind, name)
    except SpecError:
        shipped = None
    if shipped is not None and shipped.is_file() and file_sha256(shipped) == sha:
        return name
    if recorded.is_file() and file_sha256(recorded) == sha:
        return str(recorded.resolve())
    raise InputError(
        f"--data {data_path}: {attrs['key']}: no {field} file with the recorded content "
        f"(neither the shipped {name!r} nor {recorded}, read from {Path.cwd()}, has it: changed or gone)"
    )


def write_part_split(data_path: str | Path, model_path: str | Path, part: str, out: str | Path) -> dict:
    split = relative_to(part_split(data_path, model_path, part), Path(out).resolve().parent)
    write_json_atomic(out, split)
    return {"out": str(out), "name": split["name"], "scenarios": sum(len(g["yaw_indices"]) for g in split["groups"])}
