"""CE checkpoints: the weights with everything needed to trust and reuse them.

A checkpoint is a `torch.save` dict of plain types and tensors (read back with
`weights_only=True`, so loading one runs no code): format tag, configuration, weights,
the training dataset's `content_sha256`, the split seed, metrics, provenance (package
version, commit, dependency versions) and, in `last.pt`, the optimizer and scheduler
state that resuming needs. Files are written atomically, so a killed run leaves the
previous checkpoint whole. Any checkpoint that cannot be used raises `CheckpointError`,
one message naming the file.
"""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path

import torch

from cograsp_ms.ce.config import ARCHITECTURE, CEConfig, ConfigError
from cograsp_ms.ce.networks import CEModel
from cograsp_ms.errors import InputError
from cograsp_ms.provenance import provenance
from cograsp_ms.writing import atomic_output

FORMAT = "cograsp-ce-checkpoint"
VERSION = 3
"""3: the configuration names the checkpoint a run started from (`init`) and `info["seen"]`
records what the weights learnt from (seen.py); version 2 runs all started from scratch.
2: the configuration names its split protocol and `info["split"]` holds the split's
indices. Version 1 checkpoints predate protocols: they were split the `paper` way."""
EARLIER = {1: {"protocol": "paper", "init": None}, 2: {"init": None}}
"""The fields a configuration of an earlier version lacks, with the value they had then."""


class CheckpointError(InputError):
    """A checkpoint that is corrupt, not a CE checkpoint, or made by incompatible code."""


def save_checkpoint(path: str | Path, model: CEModel, data_sha256: str, metrics: dict, **extra) -> None:
    payload = {
        "format": FORMAT,
        "version": VERSION,
        "config": model.config.to_dict(),
        "model": model.state_dict(),
        "data_sha256": data_sha256,
        "split_seed": model.config.split_seed,
        "metrics": metrics,
        "provenance": provenance(),
        **extra,
    }
    with atomic_output(path) as tmp:
        torch.save(payload, tmp)


def read_checkpoint(path: str | Path) -> dict:
    """The checkpoint's dict, with "config" as a CEConfig."""
    try:
        with warnings.catch_warnings():  # torch warns before some failures; the one line below says it all
            warnings.simplefilter("ignore")
            payload = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        message = str(err)
        if "GLOBAL" not in message:  # no Python object refused: not a torch file at all (a text file, a truncated download)
            detail = " ".join(message.split("WeightsUnpickler error:", 1)[-1].split("Check the documentation")[0].split())
            raise CheckpointError(f"{path}: not a readable CE checkpoint (not a torch file: {first_sentence(detail)})") from None
        raise CheckpointError(
            f"{path}: not a CE checkpoint: it holds pickled Python objects beyond tensors and plain data, "
            "which are never loaded (they could run code)"
        ) from None
    except Exception as err:  # torch raises many types for a damaged or foreign file
        raise CheckpointError(f"{path}: not a readable CE checkpoint ({type(err).__name__}: {first_sentence(str(err))})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a CE checkpoint (no format tag {FORMAT!r})")
    version = payload.get("version")
    if not isinstance(version, int) or not 1 <= version <= VERSION:
        raise CheckpointError(f"{path}: CE checkpoint version {version!r}, this code reads versions 1 to {VERSION}")
    if version in EARLIER and isinstance(payload.get("config"), dict):
        payload["config"] = {**payload["config"], **EARLIER[version]}
    try:
        payload["config"] = CEConfig.from_dict(payload.get("config"))
    except (ConfigError, TypeError) as err:
        raise CheckpointError(f"{path}: its configuration does not match this code ({err}); retrain with this version") from None
    return payload


def first_sentence(text: str, limit: int = 200) -> str:
    """A library's message as one line: its first sentence, whole, or its first `limit`
    characters ending in an ellipsis."""
    line = " ".join(text.split())
    end = line.find(". ")
    line = line[: end + 1] if 0 <= end else line
    return line if len(line) <= limit else line[: limit - 1].rsplit(" ", 1)[0] + " …"


def load_model(path: str | Path) -> tuple[CEModel, dict]:
    """(model in eval mode, checkpoint dict)."""
    payload = read_checkpoint(path)
    model = CEModel(payload["config"], load_weights=False)
    _fill(model, payload, str(path))
    return model.eval(), payload


def _fill(model: CEModel, payload: dict, name: str) -> None:
    try:
        model.load_state_dict(payload["model"])
    except (RuntimeError, KeyError, TypeError, AttributeError) as err:
        raise CheckpointError(f"{name}: its weights do not fit this code's CE model ({first_sentence(str(err), 300)})") from None


def load_init(model: CEModel, path: str | Path) -> None:
    """Start `model` from the weights of checkpoint `path` (a run's `init`), which must have
    the model's architecture."""
    payload = read_checkpoint(path)
    config = payload["config"]
    differ = next((f for f in ARCHITECTURE if getattr(config, f) != getattr(model.config, f)), None)
    if differ is not None:
        raise CheckpointError(
            f"--init {path}: its {differ} is {getattr(config, differ)!r}, this run's {getattr(model.config, differ)!r}; "
            "a run starts only from a checkpoint of its own architecture"
        )
    _fill(model, payload, f"--init {path}")


def export_half(source: str | Path, out: str | Path) -> dict:
    """A checkpoint made small enough to ship: floating weights in fp16 (loaded back into
    the fp32 model by `load_model`), training state dropped, everything else kept."""
    payload = read_checkpoint(source)
    weights = {k: (v.half() if v.is_floating_point() else v) for k, v in payload["model"].items()}
    kept = {k: v for k, v in payload.items() if k not in ("optimizer", "scheduler", "model", "config")}
    with atomic_output(out) as tmp:
        torch.save({**kept, "config": payload["config"].to_dict(), "model": weights, "exported_from": str(source)}, tmp)
    return {"out": str(out), "bytes": Path(out).stat().st_size, "data_sha256": payload["data_sha256"]}
