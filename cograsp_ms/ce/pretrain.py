"""A self-made pretraining of the ResNet18 map encoder, without downloads.

ImageNet weights cannot be downloaded here, so the encoder learns what the planner needs
from the rendered map: it predicts the planner's occupancy rasters (walls, tables, the
object with its handles: `Scenario.occupancy`, on the map camera's pixel grid) through a
small upsampling decoder on its last block. Targets come from the scenario each record
was made from, rebuilt from the record's attributes, so they are exact. Only the
training scenarios of the split are used. Positive pixels are rare (the object covers
well under 1 % of the map), so each channel's positives are weighted by its
negative / positive ratio (at most 100).

The result is a torchvision ResNet18 state dict (its untouched `fc` included, so it loads
strictly into `torchvision.models.resnet18()`), for `map_encoder_weights` of a frozen CE
model, with a JSON sidecar (configuration, dataset hash, losses, IoU on validation).
"""

from __future__ import annotations

import time
from pathlib import Path

import h5py
import numpy as np
import torch
import torchvision
from torch import nn

from cograsp_ms.ce.config import PretrainConfig
from cograsp_ms.ce.data import dataset_sha256, split_indices
from cograsp_ms.ce.networks import normalised_map
from cograsp_ms.ce.seen import recorded, sidecar, write_split_record
from cograsp_ms.errors import InputError
from cograsp_ms.provenance import provenance
from cograsp_ms.scenario import Scenario
from cograsp_ms.writing import atomic_output, write_json_atomic

CHANNELS = ("walls", "tables", "object")


def trunk(net: torchvision.models.ResNet, x: torch.Tensor) -> torch.Tensor:
    """torchvision ResNet's convolutional blocks: (B, 512, H/32, W/32)."""
    x = net.maxpool(net.relu(net.bn1(net.conv1(x))))
    return net.layer4(net.layer3(net.layer2(net.layer1(x))))


def decoder(size: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in ((512, 128), (128, 64), (64, 32)):
        layers += [nn.Conv2d(a, b, 3, padding=1), nn.BatchNorm2d(b), nn.ReLU(), nn.Upsample(scale_factor=2, mode="bilinear")]
    return nn.Sequential(*layers, nn.Conv2d(32, len(CHANNELS), 1), nn.Upsample(size=(size, size), mode="bilinear"))


def maps_and_targets(data_path: str | Path, indices, raster_size: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(maps uint8 (N, 3, H, W), occupancy float (N, 3, raster, raster)) of scenarios `indices`."""
    maps, targets = [], []
    with h5py.File(data_path, "r") as f:
        names = sorted(f["scenarios"])
        for i in indices:
            g = f["scenarios"][names[i]]
            a = g.attrs
            scene = a["scene_file"] if Path(a["scene_file"]).exists() else a["scene"]
            obj = a["object_file"] if Path(a["object_file"]).exists() else a["object"]
            raster = Scenario.load(str(scene), str(obj), int(a["table"]), yaw_rad=float(a["yaw_rad"])).occupancy(raster_size)
            targets.append(np.stack([raster[c] for c in CHANNELS]).astype(np.float32))
            maps.append(torch.from_numpy(g["map"][()]).permute(2, 0, 1))
    return torch.stack(maps), torch.from_numpy(np.stack(targets))


def pretrain(data_path: str | Path, out_path: str | Path, config: PretrainConfig = PretrainConfig(), progress=None) -> dict:
    """Pretrain, write the state dict to out_path (and out_path + .json); returns the summary.
    `progress(epoch, done, total)` is called after every batch."""
    start = time.perf_counter()
    sha = dataset_sha256(data_path)  # first: a damaged or foreign file is refused before any work
    threads = torch.get_num_threads()
    torch.set_num_threads(config.threads)
    try:
        identities, parts = split_indices(data_path, config)
        train_idx, val_idx = parts["train"], parts["val"]
        maps, targets = maps_and_targets(data_path, train_idx, config.raster_size)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(config.seed)
            net, head = torchvision.models.resnet18(weights=None), decoder(config.raster_size)
        positives = targets.sum((0, 2, 3))
        weight = ((targets[:, 0].numel() - positives) / positives.clamp(min=1)).clamp(1, 100)
        loss_fn = nn.BCEWithLogitsLoss(pos_weight=weight.view(-1, 1, 1))
        optimizer = torch.optim.Adam([*net.parameters(), *head.parameters()], lr=config.lr)
        losses = []
        for epoch in range(config.epochs):
            net.train(), head.train()
            order = np.random.default_rng([config.seed, epoch]).permutation(len(maps))
            batches = [order[b : b + config.batch_size] for b in range(0, len(order), config.batch_size)]
            total = 0.0
            for done, batch in enumerate(batches, 1):
                batch = torch.from_numpy(batch)
                loss = loss_fn(head(trunk(net, normalised_map(maps[batch], config.map_size))), targets[batch])
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                optimizer.step()
                total += loss.item() * len(batch)
                if progress is not None:
                    progress(epoch, done, len(batches))
            losses.append(total / len(maps))
        iou = _iou(net, head, *maps_and_targets(data_path, val_idx, config.raster_size), config) if val_idx else None
    finally:
        torch.set_num_threads(threads)
    out_path = Path(out_path)
    with atomic_output(out_path) as tmp:
        torch.save(net.state_dict(), tmp)
    summary = {
        "out": str(out_path),
        "epochs": config.epochs,
        "train_loss": losses,
        "val_iou": iou,
        "train_scenarios": len(train_idx),
        "seconds": time.perf_counter() - start,
    }
    write_json_atomic(
        sidecar(out_path),
        {
            **summary,
            "config": config.to_dict(),
            "data": str(data_path),
            "data_sha256": sha,
            "trained_on": [identities[k].to_list() for k in train_idx],
            "provenance": provenance(),
        },
    )
    return summary


def export_encoder(model_path: str | Path, out_path: str | Path, seen_split) -> dict:
    """The frozen ResNet18 of a CE checkpoint as encoder weights for another run
    (`--map-encoder-weights`: e.g. a three-robot model on the two-robot model's map
    features), with a record naming every scenario of `seen_split` as seen, and what the
    checkpoint records: a superset of the maps the encoder and the checkpoint learned from,
    so a run that holds out any of them refuses it (seen.py), and the map size its features
    are for (a run at another is refused: train.py)."""
    from cograsp_ms.ce.checkpoint import load_model

    model, checkpoint = load_model(model_path)
    if not model.frozen:
        raise InputError(f"{model_path}: its map encoder was trained end to end (map_encoder scratch); only a frozen one can be exported")
    layout = torchvision.models.resnet18(weights=None).state_dict()
    weights = {k: torch.zeros_like(v) for k, v in layout.items()}  # the fc layer, which the CE model drops, stays zero
    weights.update({k.removeprefix("backbone."): v.float() for k, v in model.state_dict().items() if k.startswith("backbone.")})
    out_path = Path(out_path)
    with atomic_output(out_path) as tmp:
        torch.save(weights, tmp)
    also = recorded(model_path, checkpoint) or []  # what the checkpoint records it learnt from, beyond the split
    extra = {"from": str(model_path), "checkpoint_data_sha256": checkpoint.get("data_sha256"), "config": {"map_size": model.config.map_size}}
    record = write_split_record(out_path, seen_split, also, **extra)
    return {"out": str(out_path), "from": str(model_path), "seen_split": record["seen_split"], "seen_scenarios": record["seen_scenarios"]}


@torch.no_grad()
def _iou(net, head, maps, targets, config: PretrainConfig) -> dict[str, float]:
    """Intersection over union per channel of the thresholded prediction, over all pixels."""
    net.eval(), head.eval()
    predicted = torch.cat(
        [head(trunk(net, normalised_map(maps[b : b + config.batch_size], config.map_size))) > 0 for b in range(0, len(maps), config.batch_size)]
    )
    truth = targets > 0.5
    inter, union = (predicted & truth).sum((0, 2, 3)), (predicted | truth).sum((0, 2, 3))
    return {c: float(inter[k] / union[k]) if union[k] else float("nan") for k, c in enumerate(CHANNELS)}
