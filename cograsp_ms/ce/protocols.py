"""Evaluation protocols: how a dataset's scenarios are split into training, validation and
test parts so that what is held out is really unseen.

- `paper`: the paper's random 70 / 20 / 10 by scenario. Kept for comparison; it puts twins
  (the same physical scenario at a yaw one symmetry turn apart, symmetry.py) and 15° yaw
  neighbours on both sides, so its held-out figures are partly memorised.
- `twin-free` (default): 70 / 20 / 10 over groups of physically distinct scenarios: arcs
  of the folded yaw of each (scene, table, object) placement, so twins share a group; and
  training scenarios within `neighbour_deg` of a held-out scenario of the same placement
  are dropped from training (the buffer), so no test or validation scenario has a twin or a
  yaw neighbour in training.
- `unseen-table`: whole (scene, table) placements held out for validation and test, with
  every object and yaw on them.

A split is computed from each scenario's identity (scene and object file hashes, table,
yaw), read from the dataset's attributes, so it never depends on file order beyond the
seed, and the same rule (`forbidden_in_training`) checks that a pretrained map encoder's
training maps respect a run's held-out part.
"""

from __future__ import annotations

import math

import numpy as np

from cograsp_ms.dataset.identity import Identity
from cograsp_ms.errors import InputError
from cograsp_ms.symmetry import physical_yaw, yaw_distance

PROTOCOLS = ("paper", "twin-free", "unseen-table")
NEIGHBOUR_DEG = 15.0
"""A held-out scenario's yaw neighbours closer than this (after folding) stay out of training."""
ARC_DEG = 60.0
"""Width of the folded-yaw arcs that `twin-free` assigns as a whole."""
_EPS = 1e-6


def split(identities: list[Identity], protocol: str, fractions, seed: int) -> dict:
    """{"protocol", "train", "val", "test", "buffer"}: dataset indices of each part (sorted);
    `buffer` are scenarios left out of training because they neighbour a held-out one."""
    if protocol not in PROTOCOLS:
        raise InputError(f"protocol: expected one of {PROTOCOLS}, got {protocol!r}")
    if protocol == "paper":
        parts = _cut(np.random.default_rng(seed).permutation(len(identities)), fractions)
        groups = [[k] for k in range(len(identities))]
    else:
        keys = [_group_key(i, protocol) for i in identities]
        order = list(dict.fromkeys(keys))  # first appearance: independent of anything but the file
        members: dict = {key: [] for key in order}
        for index, key in enumerate(keys):
            members[key].append(index)
        groups = [members[key] for key in order]
        parts = _cut(np.random.default_rng(seed).permutation(len(groups)), fractions, at_least_one=True)
    train, val, test = ([k for g in part for k in groups[g]] for part in parts)
    held_out = [identities[k] for k in val + test]
    buffer = [k for k in train if forbidden_in_training(identities[k], held_out, protocol)] if protocol == "twin-free" else []
    train = sorted(set(train) - set(buffer))
    return {"protocol": protocol, "train": train, "val": sorted(val), "test": sorted(test), "buffer": sorted(buffer)}


def _group_key(identity: Identity, protocol: str):
    if protocol == "unseen-table":
        return (identity.scene, identity.table)
    arcs = max(1, round(identity.period / math.radians(ARC_DEG)))
    arc = int(physical_yaw(identity.yaw, identity.period) / (identity.period / arcs) + _EPS) % arcs
    return (*identity.placement, arc)


def _cut(order: np.ndarray, fractions, at_least_one: bool = False) -> tuple[list[int], list[int], list[int]]:
    """The parts of a seeded permutation, rounded as the paper's 70 / 20 / 10 always was;
    over groups, a held-out part with a positive fraction gets at least one group while
    training keeps one."""
    n = len(order)
    n_train, n_val = int(round(fractions[0] * n)), int(round(fractions[1] * n))
    if at_least_one and n >= 3:
        n_val = max(n_val, 1) if fractions[1] > 0 else n_val
        n_test = max(n - n_train - n_val, 1) if fractions[2] > 0 else n - n_train - n_val
        n_train = n - n_val - n_test
    order = order.tolist()
    return order[:n_train], order[n_train : n_train + n_val], order[n_train + n_val :]


def forbidden_in_training(candidate: Identity, held_out: list[Identity], protocol: str) -> bool:
    """Would the protocol keep `candidate` out of the training part, given the held-out
    scenarios? paper: the very same scenario; twin-free: a twin or a yaw neighbour within
    NEIGHBOUR_DEG on the same placement; unseen-table: any scenario on a held-out table."""
    limit = math.radians(NEIGHBOUR_DEG) + _EPS
    for h in held_out:
        if protocol == "unseen-table":
            if (h.scene, h.table) == (candidate.scene, candidate.table):
                return True
        elif h.placement == candidate.placement:
            if protocol == "paper" and abs(h.yaw - candidate.yaw) <= _EPS:
                return True
            if protocol == "twin-free" and yaw_distance(h.yaw, candidate.yaw, h.period) <= limit:
                return True
    return False
