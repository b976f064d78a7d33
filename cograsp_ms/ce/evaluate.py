"""`cograsp evaluate-model`: offline metrics of a checkpoint on a dataset file, with the
held-out part its own training stored (protocols.py), the markdown report and plots, and
optionally thresholds calibrated on held-out objects (calibration.py)."""

from __future__ import annotations

from pathlib import Path

import h5py

from cograsp_ms.ce.calibration import RULES, leave_one_group_out, rule_scores
from cograsp_ms.ce.checkpoint import CheckpointError, load_model
from cograsp_ms.ce.data import SPLITS, dataset_sha256, load_scenarios
from cograsp_ms.ce.held_out import part_indices, stored_part
from cograsp_ms.ce.metrics import scenario_metrics
from cograsp_ms.ce.seen import count_seen, refuse_seen, seen_in
from cograsp_ms.dataset.identity import Identity, dataset_identities
from cograsp_ms.dataset.torch_data import ScenarioDataset
from cograsp_ms.errors import InputError


def evaluate_model(
    data_path: str | Path,
    model_path: str | Path,
    split: str = "test",
    out_dir: str | Path | None = None,
    calibrate_by: str | None = None,
    include_seen: bool = False,
) -> dict:
    """Offline metrics of a checkpoint on a split of a dataset file; with `out_dir`, also the
    markdown report, the ROC plot and an affinity heat-map there. "train", "val" and "test"
    are the checkpoint's own split of its training dataset; any other dataset (e.g. the
    generalization split) is evaluated whole, with split "all". `calibrate_by="object"`
    adds the classification under thresholds calibrated leave-one-object-out
    (calibration.py), beside the stored one. `seen_scenarios` counts the scored scenarios
    the model saw (or a twin or yaw neighbour of: seen.py), None where nothing records what
    it saw; a whole dataset with any is refused unless `include_seen`, as its metrics would
    not be held out (a checkpoint's own parts are held out as its protocol says)."""
    if split not in SPLITS:
        raise InputError(f"--split: expected one of {SPLITS}, got {split!r}")
    model, checkpoint = load_model(model_path)
    if checkpoint.get("threshold") is None:
        raise CheckpointError(f"{model_path}: a checkpoint of an unfinished run (no validation threshold); rerun its training command to finish it")
    if split == "all":
        sha = dataset_sha256(data_path)  # verified before anything else reads the file
        indices, protocol = list(range(len(ScenarioDataset(data_path)))), None
    else:
        indices, protocol = part_indices(data_path, model_path, checkpoint, split, "; evaluate it whole with --split all")
        sha = checkpoint["data_sha256"]  # part_indices checked the file against it
    seen = _seen(data_path, model_path, checkpoint, indices, own=sha == checkpoint["data_sha256"])
    refuse_seen(seen if split == "all" else 0, len(indices), f"--data {data_path}", model_path, include_seen)
    results, curves = scenario_metrics(model, load_scenarios(data_path, indices), checkpoint["threshold"])
    results |= {"split": split, "protocol": protocol, "data": str(data_path), "data_sha256": sha, "model": str(model_path), "seen_scenarios": seen}
    if calibrate_by is not None:
        results["calibration"] = _calibrations(data_path, indices, curves["scored"], model.config.tau, calibrate_by)
    if out_dir is not None:
        from cograsp_ms.ce.report import write_evaluation  # matplotlib only when a report is asked for

        results["report"] = write_evaluation(results, curves, Path(out_dir))
    return results


def _seen(data_path, model_path, checkpoint: dict, indices: list[int], own: bool) -> int | None:
    """How many of the scenarios `indices` the model saw (or a twin or yaw neighbour of). On
    its own dataset (`own`), its training part and what the checkpoint records besides (a
    record beside an older file may name the whole dataset); on another, its record
    (seen.py), None without one."""
    identities = dataset_identities(data_path)
    scored = [identities[k] for k in indices]
    if own:
        trained = [identities[k] for k in stored_part(data_path, checkpoint, "train")[0]]
        return count_seen(trained + [Identity.from_list(v) for v in checkpoint.get("info", {}).get("seen", [])], scored)
    return seen_in(model_path, scored, checkpoint)


CALIBRATE_BY = ("object",)


def _calibrations(data_path, indices, scored, tau: float, by: str) -> dict:
    """Classification of each calibration rule with leave-one-`by`-out thresholds."""
    if by not in CALIBRATE_BY:
        raise InputError(f"--calibrate-by: expected one of {CALIBRATE_BY}, got {by!r}")
    with h5py.File(data_path, "r") as f:
        names = sorted(f["scenarios"])
        groups = [str(f["scenarios"][names[k]].attrs["object"]) for k in indices]
    if len(set(groups)) < 2:
        raise InputError(
            f"--calibrate-by {by}: {data_path} has one {by} only ({groups[0] if groups else 'none'}); "
            "calibrating on held-out objects needs at least two"
        )
    return {
        "by": by,
        "groups": sorted(set(groups)),
        **{rule: leave_one_group_out([rule_scores(A, S, tau, rule) for A, S in scored], groups) for rule in RULES},
    }
