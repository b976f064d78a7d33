"""What weights have learnt from, by scenario identity, so that no run starts from weights
that saw a scenario it holds out (or, under its protocol, a twin, a yaw neighbour or the
table of one).

Where the record is:
- a CE checkpoint written by `train` names it itself (`info["seen"]`): its training and
  validation parts, with whatever its map encoder and its `init` checkpoint saw;
- any other weights (a pretrained or exported map encoder, a checkpoint made before records
  existed) have a JSON file beside them, WEIGHTS.json, whose "trained_on" lists identities:
  `cograsp pretrain-map` and `cograsp export-encoder` write one, and `cograsp record-seen`
  writes one naming a whole split (a superset of what the weights learnt from).
Weights with neither are refused: nothing says what they saw.
"""

from __future__ import annotations

import json
from pathlib import Path

from cograsp_ms.ce.protocols import forbidden_in_training
from cograsp_ms.dataset.identity import Identity, split_identities
from cograsp_ms.errors import InputError
from cograsp_ms.provenance import provenance
from cograsp_ms.writing import write_json_atomic


def sidecar(weights: str | Path) -> Path:
    """The JSON beside weights: what they learned from (and, for a pretrained encoder, its
    configuration)."""
    weights = Path(weights)
    return weights.with_name(weights.name + ".json")


def seen_identities(weights: str | Path, flag: str, checkpoint: dict | None = None) -> list[Identity]:
    """Every scenario `weights` may have learnt from: the record in `checkpoint` (the file
    read as a CE checkpoint, if it is one) and the one beside the file, together."""
    record = sidecar(weights)
    seen = [Identity.from_list(v) for v in (checkpoint or {}).get("info", {}).get("seen", [])]
    recorded = checkpoint is not None and "seen" in checkpoint.get("info", {})
    try:
        seen += [Identity.from_list(v) for v in json.loads(record.read_text())["trained_on"]]
    except FileNotFoundError:
        if not recorded:
            raise InputError(
                f"{flag} {weights}: no record of the scenarios it learnt from ({'none in the checkpoint, ' if checkpoint else ''}"
                f"no {record.name} beside it), so it may "
                f"have seen this run's held-out scenarios; write one with `cograsp record-seen --weights {weights} --seen-split SPLIT` "
                "naming a split that covers its training data"
            ) from None
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise InputError(f"{flag} {weights}: {record.name} is not a readable record of what it saw ({type(err).__name__}: {err})") from None
    return seen


def check_unseen(seen: list[Identity], held_out: list[Identity], protocol: str, weights: str | Path, flag: str) -> None:
    """Refuse weights that saw a scenario the run holds out, under the protocol's rule."""
    leaked = next((s for s in seen if forbidden_in_training(s, held_out, protocol)), None)
    if leaked is not None:
        raise InputError(
            f"{flag} {weights}: trained on scenarios this run holds out under --protocol {protocol} "
            f"(e.g. table {leaked.table} at yaw {leaked.yaw:.4f} rad of scene {leaked.scene[:12]}…); "
            "start from weights that never saw this run's validation and test parts"
        )


def unique(identities: list[Identity]) -> list[list]:
    """The identities as a record's lists, each once, in first-seen order."""
    return [list(i) for i in dict.fromkeys(tuple(i.to_list()) for i in identities)]


def write_split_record(weights: str | Path, seen_split, **extra) -> dict:
    """WEIGHTS.json naming every scenario of `seen_split` (splits.Split) as seen."""
    summary = {"weights": str(weights), "seen_split": seen_split.name, "seen_scenarios": len(seen_split.scenarios)}
    record = {**summary, "seen_split_sha256": seen_split.sha256, "trained_on": unique(split_identities(seen_split))}
    write_json_atomic(sidecar(weights), {**record, **extra, "provenance": provenance()})
    return summary
