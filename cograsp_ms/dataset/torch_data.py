"""A torch `Dataset` over a dataset file: one item per scenario, as the CE model reads it.

The HDF5 file is opened lazily in each process (h5py handles do not survive a fork),
and items are returned as tensors in the model frame (record.py): the map as float
(3, H, W) in [0, 1], V (n, 2), G (m, 6), the handle ids (m,), S (m, m) and the reason
codes (m, m); in a three-robot dataset also the labelled triples (n, 3) and their reason
codes (n,). Scenarios have different m, so batching is the model's collate's concern.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import torch
from torch.utils.data import Dataset

from cograsp_ms.dataset.store import TEAM_ARRAYS


class ScenarioDataset(Dataset):
    def __init__(self, path: str | Path, indices=None):
        self.path = Path(path)
        with h5py.File(self.path, "r") as f:
            self.names = sorted(f["scenarios"])
        self.indices = list(range(len(self.names))) if indices is None else list(indices)
        self._file = None

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, item: int) -> dict:
        if self._file is None:
            self._file = h5py.File(self.path, "r")
        g = self._file["scenarios"][self.names[self.indices[item]]]
        image = torch.from_numpy(g["map"][()]).permute(2, 0, 1).float() / 255.0
        teams = {k: torch.from_numpy(g[k][()].astype(np.int64)) for k in TEAM_ARRAYS if k in g}
        return {
            **teams,
            "index": self.indices[item],
            "map": image,
            "V": torch.from_numpy(g["V"][()]),
            "G": torch.from_numpy(g["G"][()]),
            "handle": torch.from_numpy(g["handle"][()].astype(np.int64)),
            "S": torch.from_numpy(g["S"][()]),
            "reason": torch.from_numpy(g["reason"][()].astype(np.int64)),
        }

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_file"] = None
        return state
