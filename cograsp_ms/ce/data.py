"""Scenarios of a dataset file, held in memory the way training and evaluation read them.

A scenario is a dict as `ScenarioDataset` gives it (map, V, G, handle, S), with the map
kept as uint8 (the file's own values: a quarter of the float memory) and `prepared`
holding what the model reads in canonical order (inputs.py), computed once per scenario.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from cograsp_ms.ce.inputs import prepare
from cograsp_ms.ce.protocols import split
from cograsp_ms.dataset.identity import dataset_identities
from cograsp_ms.dataset.store import verify
from cograsp_ms.dataset.torch_data import ScenarioDataset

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


def load_scenarios(path: str | Path, indices) -> list[dict]:
    dataset = ScenarioDataset(path, indices)
    out = []
    for k in range(len(dataset)):
        item = dataset[k]
        item["map"] = (item["map"] * 255).round().to(torch.uint8)
        del item["reason"]
        out.append(with_prepared(item))
    return out


def with_prepared(scenario: dict) -> dict:
    """The scenario with `prepared`: vertex features, candidate features, S and handles in
    canonical order, as numpy where the sampler reads them."""
    vf, gf, order = prepare(scenario["V"], scenario["G"], scenario["handle"])
    order = order.numpy()
    S = np.asarray(scenario["S"], dtype=bool)[order][:, order]
    handle = np.asarray(scenario["handle"])[order]
    return {**scenario, "prepared": {"vf": vf, "gf": gf, "S": S, "handle": handle}}
