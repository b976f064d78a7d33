"""`cograsp generate`: a split's scenarios labelled and rendered into one dataset file.

The writer (this process) owns the output: it checks `--out` before any work, streams
finished scenarios from the backend into the journal, and assembles the HDF5 file once
all are in (store.py). Same command after a kill: it continues where it stopped. Same
split, seed and planner configuration: the same `content_sha256`.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cograsp_ms import __version__
from cograsp_ms.dataset import store
from cograsp_ms.dataset.record import G_FIELDS, V_FIELDS
from cograsp_ms.dataset.splits import Split
from cograsp_ms.planning.planner import FAST, PlannerConfig
from cograsp_ms.provenance import code_info, dependency_versions, file_sha256
from cograsp_ms.specs import SpecError

MODEL_FRAME = "map: (x - cx, y - cy) / (side / 2) with (cx, cy, side) = map_extent; image up = +x, right = -y"


@dataclass(frozen=True)
class GenerateOptions:
    workers: int = os.cpu_count() or 1
    ray_address: str | None = None
    use_ray: bool = False
    limit: int | None = None
    seed: int = 0
    map_size: int = 224
    overwrite: bool = False
    config: PlannerConfig = FAST
    teams: int | None = None
    """A three-robot dataset: every scenario's triples labelled too, at most this many
    (a uniform sample beyond); None: pairs only."""


def identity(split: Split, options: GenerateOptions, count: int) -> dict:
    """What makes two runs the same run (a journal or file with other values is not resumed)."""
    ident = {
        "format": "cograsp-ms-dataset",
        "schema_version": store.SCHEMA_VERSION,
        "split_name": split.name,
        "split_sha256": split.sha256,
        "scenarios": count,
        "seed": options.seed,
        "map_size": options.map_size,
        "planner_config": asdict(options.config),
        "package_version": __version__,
        **({} if options.teams is None else {"robots": 3, "team_labels": options.teams}),
    }
    return json.loads(json.dumps(ident))  # as it reads back from run.json and the file (tuples become lists)


def generate(split: Split, out: str | Path, options: GenerateOptions, progress=None) -> dict:
    """Generate (or finish, or find already done) the dataset; returns the summary."""
    start = time.perf_counter()
    out = Path(out)
    entries = split.scenarios[: options.limit] if options.limit is not None else split.scenarios
    ident = identity(split, options, len(entries))
    if out.exists() and not options.overwrite:
        return _existing(out, ident, start)
    journal = store.Journal(out, ident)
    done = journal.open(options.overwrite)
    if progress is not None:
        progress.reset(total=len(entries))
        progress.update(len(done))
    jobs = {i: e for i, e in enumerate(entries) if i not in done}
    peaks = _run(jobs, journal, options, progress) if jobs else {}
    attrs = {
        **ident,
        **{k: v for k, v in code_info().items() if k != "version"},
        "dependencies": dependency_versions(),
        "split_source": split.source,
        "reason_names": store.reason_names(),
        "V_fields": list(V_FIELDS),
        "G_fields": list(G_FIELDS),
        "model_frame": MODEL_FRAME,
    }
    digest = store.assemble(journal, len(entries), attrs)
    journal.remove()
    summary = {**summarize(out), "content_sha256": digest, "seconds": time.perf_counter() - start, "out": str(out)}
    return summary | {"label_workers": len(peaks), "label_worker_peak_rss_bytes": sorted(peaks.values(), reverse=True)}


def _existing(out: Path, ident: dict, start: float) -> dict:
    attrs = store.read_attrs(out, "; use --overwrite to replace it")
    theirs = {k: (json.loads(attrs[k]) if k == "planner_config" else attrs.get(k)) for k in ident}
    different = [k for k in ident if theirs[k] != ident[k]]
    if different:
        raise SpecError(f"{out}: a dataset of another run (differs in {', '.join(different)}); pass --overwrite to replace it")
    return {**summarize(out), "content_sha256": attrs["content_sha256"], "seconds": time.perf_counter() - start, "out": str(out)}


def _run(jobs: dict, journal: store.Journal, options: GenerateOptions, progress) -> dict[int, int]:
    """Label and render the jobs into the journal; the peak resident memory of each labelling
    worker process (by process id) as this run saw it."""
    from cograsp_ms.dataset.runners import ProcessPool, RayCluster

    backend = RayCluster(options.workers, options.ray_address) if options.use_ray else ProcessPool(options.workers)
    halves: dict[int, dict] = {}
    peaks: dict[int, int] = {}
    try:
        for index, kind, payload in backend.results(jobs, options.config, options.map_size, options.seed, options.teams):
            if kind == "label":
                peaks[payload["worker"]] = max(peaks.get(payload["worker"], 0), payload["peak_rss_bytes"])
            half = halves.setdefault(index, {})
            half[kind] = payload
            if len(half) == 2:
                record, attrs = _record(jobs[index], half.pop("label"), *half.pop("map"))
                journal.add(index, record, attrs)
                del halves[index]
                if progress is not None:
                    progress.update(1)
    finally:
        backend.close()
    return peaks


def _record(entry, labels: dict, image: np.ndarray, render_seconds: float) -> tuple[dict, dict]:
    scenario = entry.load()
    record = {**{k: labels[k] for k in (*store.ARRAYS, *store.TEAM_ARRAYS) if k != "map" and k in labels}, "map": image}
    attrs = {
        "key": entry.key(),
        "scene": scenario.scene.name,
        "object": scenario.obj.name,
        "scene_file": entry.scene,
        "object_file": entry.object,
        "scene_sha256": file_sha256(entry.scene),
        "object_sha256": file_sha256(entry.object),
        "table": entry.table,
        "yaw_index": entry.yaw_index,
        "yaw_count": entry.yaw_count,
        "yaw_rad": entry.yaw,
        "map_extent": list(scenario.map_extent),
        "candidate_seconds": labels["candidate_seconds"],
        "label_seconds": labels["label_seconds"],
        "render_seconds": render_seconds,
        **({"team_label_seconds": labels["team_label_seconds"]} if "triples" in labels else {}),
    }
    return record, attrs


def summarize(path: Path) -> dict:
    """Scenario, pair and feasible counts of a dataset file."""
    import h5py

    with h5py.File(path, "r") as f:
        scenarios = f["scenarios"]
        ms = [scenarios[k]["G"].shape[0] for k in scenarios]
        feasible = sum(int(np.count_nonzero(scenarios[k]["S"][()])) for k in scenarios)
    return {"scenarios": len(ms), "pairs": sum(m * (m - 1) for m in ms), "feasible": feasible}
