"""Scenarios of a dataset file, held in memory the way training and evaluation read them.

A `TrainingScenario` is what `ScenarioDataset` gives (map, V, G, handle, S, the index in
the file), with the map kept as uint8 (the file's own values: a quarter of the float
memory) and `canonical` holding what the model reads in canonical order (inputs.py),
computed once per scenario. Per-scenario caches (frozen map features) key on `index`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from cograsp_ms.ce.inputs import prepare
from cograsp_ms.ce.protocols import split
from cograsp_ms.ce.team_loss import partners
from cograsp_ms.dataset.identity import dataset_identities
from cograsp_ms.dataset.store import verify
from cograsp_ms.dataset.torch_data import ScenarioDataset
from cograsp_ms.reasons import FEASIBLE_CODES

SPLITS = ("train", "val", "test", "all")


def dataset_sha256(path: str | Path) -> str:
    """The file's `content_sha256`, verified against its records (store.verify): a
    SpecError naming the file if it is not a dataset or is damaged."""
    return verify(Path(path))


def split_indices(path: str | Path, config) -> tuple[list, dict]:
    """(identity of every scenario, the run's parts under its protocol with "all"): the
    identities come along so that checking an encoder or recording what one saw does not
    read them again."""
    identities = dataset_identities(path)
    parts = split(identities, config.protocol, config.split_fractions, config.split_seed)
    return identities, {**parts, "all": list(range(len(identities)))}


@dataclass(frozen=True, eq=False)
class Canonical:
    """A scenario's model inputs in canonical candidate order (inputs.prepare): vertex and
    candidate features, and S and the handles as numpy, where the context sampler reads them."""

    vf: torch.Tensor
    gf: torch.Tensor
    S: np.ndarray
    handle: np.ndarray
    teams: tuple[list, list] | None = None
    """A three-robot scenario's (DC, infeasible) context tuples of each centre (team_loss.partners)."""


@dataclass(frozen=True, eq=False)
class TrainingScenario:
    """One scenario of a dataset file as training and metrics read it (file order), with
    its `canonical` inputs; `index` is its position in the file."""

    index: int
    map: torch.Tensor
    """(3, H, W) uint8, or float in [0, 1]."""
    V: torch.Tensor
    G: torch.Tensor
    handle: torch.Tensor
    S: torch.Tensor
    canonical: Canonical
    reason: np.ndarray | None = None
    """(m, m) int8 Reason codes of the pairs, where the file's were read (the screened
    ranking's offline top-k, metrics.py)."""


def load_scenarios(path: str | Path, indices) -> list[TrainingScenario]:
    dataset = ScenarioDataset(path, indices)
    out = []
    for k in range(len(dataset)):
        item = dataset[k]
        image = (item["map"] * 255).round().to(torch.uint8)
        teams = (item["triples"].numpy(), item["triple_reason"].numpy()) if "triples" in item else None
        reason = item["reason"].numpy().astype(np.int8)
        out.append(training_scenario(item["index"], image, item["V"], item["G"], item["handle"], item["S"], reason, teams))
    return out


def training_scenario(index: int, image, V, G, handle, S, reason: np.ndarray | None = None, teams=None) -> TrainingScenario:
    """The scenario with its canonical inputs computed; `teams`: (triples (n, 3), their
    reason codes (n,)) of a three-robot scenario."""
    vf, gf, order = prepare(V, G, handle)
    order = order.numpy()
    tuples = None
    if teams is not None:
        position = np.argsort(order)  # file index -> canonical index
        triples, codes = teams
        tuples = partners(np.sort(position[np.asarray(triples)], axis=1), np.isin(codes, FEASIBLE_CODES), len(order))
    canonical = Canonical(vf, gf, np.asarray(S, dtype=bool)[order][:, order], np.asarray(handle)[order], tuples)
    return TrainingScenario(index, image, V, G, handle, S, canonical, reason)
