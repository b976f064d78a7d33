"""`cograsp merge-datasets`: one dataset file from several made the same way.

Training on the shipped split and a procedural one together (issue 29) is training on
one file: the scenario groups of the inputs, in the order given, renumbered, each with
its own attributes (scene, object, table, yaw and the specs' hashes, so the protocols'
twin and table grouping work across the inputs). Inputs are verified first and must
agree on everything that makes their records comparable (`SAME`: map size, planner
configuration, schema, field and reason names); the merged file's content_sha256 runs
over the records in the merged order, like any dataset's, and `merged_from` lists each
input's name, hash and scenario count. Written atomically (writing.py).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import h5py

from cograsp_ms.dataset.store import _read_group, _update, read_attrs, verify, write_file_attrs
from cograsp_ms.errors import InputError
from cograsp_ms.provenance import code_info
from cograsp_ms.writing import atomic_output

SAME = ("schema_version", "map_size", "planner_config", "reason_names", "V_fields", "G_fields", "model_frame")
"""File attributes every input must share: records made otherwise do not mix."""


def merge_datasets(inputs: list[str | Path], out: str | Path) -> dict:
    """Write `out` from the datasets `inputs` (at least two); returns its summary."""
    inputs = [Path(p) for p in inputs]
    if len(inputs) < 2:
        raise InputError("merge-datasets: expected at least two dataset files")
    if Path(out).resolve() in {p.resolve() for p in inputs}:
        raise InputError(f"--out {out}: is one of the inputs; write the merged file elsewhere")
    hashes = [verify(p) for p in inputs]
    attrs = [read_attrs(p) for p in inputs]
    for path, theirs in zip(inputs[1:], attrs[1:]):
        for key in SAME:
            if theirs.get(key) != attrs[0].get(key):
                raise InputError(f"{path}: {key} differs from {inputs[0]}'s; only datasets made with the same settings merge")
    digest, count = hashlib.sha256(), 0
    with atomic_output(out) as tmp:
        with h5py.File(tmp, "w", track_order=True) as f:
            merged = f.create_group("scenarios", track_order=True)
            for path in inputs:
                with h5py.File(path, "r") as source:
                    group = source["scenarios"]
                    for name in sorted(group):
                        _update(digest, _read_group(path, group, name))
                        source.copy(group[name], merged, name=f"{count:06d}")
                        count += 1
            sources = [
                {"file": str(p), "split_name": a["split_name"], "content_sha256": h, "scenarios": int(a["scenarios"])}
                for p, a, h in zip(inputs, attrs, hashes)
            ]
            write_file_attrs(
                f,
                {
                    "format": "cograsp-ms-dataset",
                    **{key: attrs[0][key] for key in SAME},
                    "split_name": "+".join(s["split_name"] for s in sources),
                    "split_sha256": hashlib.sha256(json.dumps([a["split_sha256"] for a in attrs]).encode()).hexdigest(),
                    "split_source": [a.get("split_source") for a in attrs],
                    "seed": [int(a["seed"]) for a in attrs],
                    "merged_from": sources,
                    **code_info(),
                    "content_sha256": digest.hexdigest(),
                    "scenarios": count,
                },
            )
    return {"out": str(out), "scenarios": count, "content_sha256": digest.hexdigest(), "merged_from": sources}
