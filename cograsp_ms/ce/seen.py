"""What weights have learnt from, by scenario identity, so that no run starts from weights
that saw a scenario it holds out (or, under its protocol, a twin, a yaw neighbour or the
table of one).

Where the record is:
- a CE checkpoint written by `train` names it itself (`info["seen"]`): its training part,
  with whatever its map encoder and its `init` checkpoint saw (validation scenarios only
  chose the epoch, and the protocols let them neighbour test ones);
- any other weights (a pretrained or exported map encoder, a checkpoint made before records
  existed) have a JSON file beside them, WEIGHTS.json, whose "trained_on" lists identities:
  `cograsp pretrain-map` and `cograsp export-encoder` write one, and `cograsp record-seen`
  writes one naming a checkpoint's own training part or a whole split (a superset).
Weights with neither are refused: nothing says what they saw.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from cograsp_ms.ce.protocols import forbidden_in_training
from cograsp_ms.dataset.identity import Identity, dataset_identities, split_identities
from cograsp_ms.errors import InputError
from cograsp_ms.provenance import provenance
from cograsp_ms.writing import write_json_atomic


def sidecar(weights: str | Path) -> Path:
    """The JSON beside weights: what they learned from (and, for a pretrained encoder, its
    configuration)."""
    weights = Path(weights)
    return weights.with_name(weights.name + ".json")


def recorded(weights: str | Path, checkpoint: dict | None = None) -> list[Identity] | None:
    """Every scenario `weights` may have learnt from, from the record in `checkpoint` (the
    file read as a CE checkpoint, if it is one) and the one beside the file together; None
    where neither exists."""
    record = sidecar(weights)
    info = (checkpoint or {}).get("info", {})
    seen = [Identity.from_list(v) for v in info.get("seen", [])]
    try:
        seen += [Identity.from_list(v) for v in json.loads(record.read_text())["trained_on"]]
    except FileNotFoundError:
        return seen if "seen" in info else None
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise InputError(f"{weights}: {record.name} is not a readable record of what it saw ({type(err).__name__}: {err})") from None
    return seen


def seen_identities(weights: str | Path, flag: str, checkpoint: dict | None = None) -> list[Identity]:
    """`recorded`, or a refusal naming the flag where nothing records what the weights saw."""
    seen = recorded(weights, checkpoint)
    if seen is None:
        raise InputError(
            f"{flag} {weights}: no record of the scenarios it learnt from ({'none in the checkpoint, ' if checkpoint else ''}"
            f"no {sidecar(weights).name} beside it), so it may have seen this run's held-out scenarios; write one with "
            f"`cograsp record-seen --weights {weights}` and --data (a checkpoint's own dataset) "
            "or --seen-split (a split covering what it learnt from)"
        )
    return seen


def count_seen(seen: list[Identity], scenarios: list[Identity]) -> int:
    """How many of `scenarios` are in `seen`, or a twin or a yaw neighbour of one there (the
    `twin-free` rule: what weights may have memorised, whatever protocol they trained under)."""
    by_placement: dict[tuple, list[Identity]] = {}
    for s in seen:
        by_placement.setdefault(s.placement, []).append(s)
    return sum(forbidden_in_training(s, by_placement.get(s.placement, []), "twin-free") for s in scenarios)


def check_unseen(seen: list[Identity], held_out: list[Identity], protocol: str, weights: str | Path, flag: str) -> None:
    """Refuse weights that saw a scenario the run holds out, under the protocol's rule."""
    leaked = next((s for s in seen if forbidden_in_training(s, held_out, protocol)), None)
    if leaked is not None:
        raise InputError(
            f"{flag} {weights}: trained on scenarios this run holds out under --protocol {protocol} "
            f"(e.g. table {leaked.table} at yaw {leaked.yaw:.4f} rad of scene {leaked.scene[:12]}…); "
            "start from weights that never saw this run's validation and test parts"
        )


def seen_in(model_path: str | Path, scenarios: list[Identity], checkpoint: dict | None = None) -> int | None:
    """`count_seen` of a CE checkpoint's record over `scenarios`; None without a record."""
    if checkpoint is None:
        from cograsp_ms.ce.checkpoint import read_checkpoint

        checkpoint = read_checkpoint(model_path)
    seen = recorded(model_path, checkpoint)
    return None if seen is None else count_seen(seen, scenarios)


def refuse_seen(count: int | None, total: int, where: str, model_path: str | Path, include_seen: bool) -> None:
    """An evaluation's refusal of scenarios the model saw, unless `include_seen`."""
    if count and not include_seen:
        raise InputError(
            f"{where}: {count} of its {total} scenarios (or a twin or yaw neighbour of each) are in what {model_path} learnt from, "
            "so its results there are not held out; evaluate on scenarios it never saw (another split, or the held-out part of "
            "a model trained under the twin-free or unseen-table protocol: `cograsp held-out`), or pass --include-seen"
        )


def warn_unrecorded(model_path: str | Path) -> None:
    """Say on stderr that the evaluated model records nothing of what it saw."""
    print(f"{model_path} records nothing of what it learnt from: whether these scenarios are held out is unknown", file=sys.stderr)


def unique(identities: list[Identity]) -> list[list]:
    """The identities as a record's lists, each once, in first-seen order."""
    return [list(i) for i in dict.fromkeys(tuple(i.to_list()) for i in identities)]


def write_split_record(weights: str | Path, seen_split, also: list[Identity] = (), **extra) -> dict:
    """WEIGHTS.json naming every scenario of `seen_split` (splits.Split), and `also`, as seen."""
    summary = {"weights": str(weights), "seen_split": seen_split.name, "seen_scenarios": len(seen_split.scenarios)}
    record = {**summary, "seen_split_sha256": seen_split.sha256, "trained_on": unique(split_identities(seen_split) + list(also))}
    write_json_atomic(sidecar(weights), {**record, **extra, "provenance": provenance()})
    return summary


def write_training_record(checkpoint_path: str | Path, data_path: str | Path) -> dict:
    """CHECKPOINT.json naming the training part of its own dataset `data_path` as seen, with
    what its map encoder's record names if that is at hand. Without it the record holds
    for an encoder pretrained on this dataset only: training refused one that saw any of its
    held-out scenarios, so within it the encoder saw the training part at most."""
    from cograsp_ms.ce.checkpoint import read_checkpoint
    from cograsp_ms.ce.held_out import part_indices

    checkpoint = read_checkpoint(checkpoint_path)
    train, protocol = part_indices(data_path, checkpoint_path, checkpoint, "train")
    identities = dataset_identities(data_path)
    encoder = checkpoint["config"].map_encoder_weights
    encoder_seen = (recorded(encoder) or []) if encoder is not None and Path(encoder).is_file() else []
    summary = {"weights": str(checkpoint_path), "data": str(data_path), "protocol": protocol, "seen_scenarios": len(train)}
    record = {**summary, "data_sha256": checkpoint["data_sha256"], "trained_on": unique([identities[k] for k in train] + encoder_seen)}
    write_json_atomic(sidecar(checkpoint_path), {**record, "provenance": provenance()})
    return summary
