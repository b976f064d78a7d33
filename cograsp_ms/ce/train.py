"""Training the CE model: `train(data_path, out_dir, config)` (what `cograsp train` calls)
and `fit` on scenarios already in memory.

Batching. A batch is up to `batch_size` centres of one scenario, so the map, V and G are
encoded once per batch and every centre shares them; scenario order and the centres of
each scenario are shuffled every epoch. Only centres with a feasible partner enter
batches (the others contribute zero to the objective, loss.py). A frozen backbone's
features are computed once per scenario and cached. A three-robot dataset (its scenarios
carry labelled triples) trains the same networks with the N-robot objective over tuples
(team_loss.py) instead, its centres those with a feasible triple.

Reproducibility. Initialisation draws from torch's generator seeded with `seed`; every
later random choice (orders, negatives) comes from numpy generators derived from
(seed, epoch), and validation negatives from a fixed one, so validation losses compare
across epochs and the random state to resume an epoch is its number. With the same seed
and thread count (set for the run, recorded in the config) a run gives the same weights.

Outputs in out_dir: `model.pt` (best by validation loss; when training ends it gains the
validation F1 threshold and metrics), `last.pt` (every epoch, with optimizer and scheduler
state: a killed run started again with the same command resumes there, and a finished
one given more `epochs` continues), `metrics.csv`,
`curves.png` and `run.json` (configuration, dataset hash, split, metrics, provenance).
"""

from __future__ import annotations

import csv
import io
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from cograsp_ms.ce.checkpoint import CheckpointError, load_init, read_checkpoint, save_checkpoint
from cograsp_ms.ce.config import CEConfig
from cograsp_ms.ce.data import TrainingScenario, dataset_sha256, load_scenarios, split_indices
from cograsp_ms.ce.loss import context_size, negative_sampling_loss, sample_contexts
from cograsp_ms.ce.metrics import scenario_metrics
from cograsp_ms.ce.networks import CEModel
from cograsp_ms.ce.seen import check_unseen, seen_identities, sidecar, unique
from cograsp_ms.ce.team_loss import sample_team_contexts, team_context_size, tuple_scores
from cograsp_ms.errors import InputError
from cograsp_ms.provenance import file_sha256, provenance
from cograsp_ms.writing import write_json_atomic, write_text_atomic

METRIC_FIELDS = ("epoch", "train_loss", "val_loss", "lr", "seconds")
VALIDATION_STREAM = 1
TRAINING_STREAM = 0


def train(data_path: str | Path, out_dir: str | Path, config: CEConfig = CEConfig(), progress=None) -> dict:
    """Train on the training part of a dataset file under the config's protocol (validation
    on its validation part) and return the summary {epochs, best_val_loss, best_epoch,
    threshold, seconds, ...}. The split is stored in every checkpoint, with every scenario
    the weights learnt from (`info["seen"]`: the training part, and what the map encoder
    and the `init` checkpoint saw); weights to start from that saw a held-out
    scenario are refused (seen.py)."""
    sha = dataset_sha256(data_path)  # first: a file that is not a dataset fails here, with a clear message
    identities, parts = split_indices(data_path, config)
    held_out = [identities[k] for k in parts["val"] + parts["test"]]
    inherited = []
    for flag, weights in (("--map-encoder-weights", config.map_encoder_weights), ("--init", config.init)):
        if weights is not None:
            seen = seen_identities(weights, flag, read_checkpoint(weights) if flag == "--init" else None)
            check_unseen(seen, held_out, config.protocol, weights, flag)
            inherited += seen
    _check_encoder_size(config)
    info = {
        "data": str(data_path),
        "split_sizes": {k: len(parts[k]) for k in ("train", "val", "test", "buffer")},
        "split": {k: parts[k] for k in ("protocol", "train", "val", "test", "buffer")},
        "seen": unique([identities[k] for k in parts["train"]] + inherited),
    }
    return fit(load_scenarios(data_path, parts["train"]), load_scenarios(data_path, parts["val"]), out_dir, config, sha, progress, info)


def _check_encoder_size(config: CEConfig) -> None:
    """A pretrained encoder learnt its features at its record's map size; at another the
    frozen blocks see other scales, so the mix is refused (`pretrain-map --map-size`)."""
    if config.map_encoder_weights is None or not sidecar(config.map_encoder_weights).exists():
        return
    record = json.loads(sidecar(config.map_encoder_weights).read_text())
    size = record.get("config", {}).get("map_size")
    if size is not None and size != config.map_size:
        raise InputError(
            f"--map-encoder-weights {config.map_encoder_weights}: pretrained at map size {size}, this run's --map-size is {config.map_size}"
        )


def fit(
    train_scenarios: list[TrainingScenario],
    val_scenarios: list[TrainingScenario],
    out_dir: str | Path,
    config: CEConfig,
    data_sha256: str,
    progress=None,
    info: dict | None = None,
) -> dict:
    """Train on scenarios with their canonical inputs (data.training_scenario); `progress(epoch, done, total)` is
    called after every batch. Resumes from out_dir/last.pt when it holds this run."""
    threads = torch.get_num_threads()
    torch.set_num_threads(config.threads)
    try:
        return _Run(train_scenarios, val_scenarios, Path(out_dir), config, data_sha256, info or {}).run(progress)
    finally:
        torch.set_num_threads(threads)


class _Run:
    def __init__(self, train_scenarios, val_scenarios, out: Path, config: CEConfig, data_sha256: str, info: dict):
        self.out, self.config, self.data_sha256 = out, config, data_sha256
        self.train_set, self.val_set = train_scenarios, val_scenarios
        self.last = out / "last.pt"
        resume = read_checkpoint(self.last) if self.last.exists() else None
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(config.seed)
            self.model = CEModel(config, load_weights=resume is None)
        if config.init is not None and resume is None:
            load_init(self.model, config.init)
        self.optimizer = torch.optim.AdamW(
            [p for p in self.model.parameters() if p.requires_grad], lr=config.lr, weight_decay=config.weight_decay, fused=True
        )
        self.scheduler = torch.optim.lr_scheduler.ReduceLROnPlateau(self.optimizer, mode="min", factor=config.lr_factor, patience=config.lr_patience)
        self.history: list[dict] = []
        self.best = {"val_loss": float("inf"), "epoch": None}
        hashes = {
            f"{name}_sha256": file_sha256(path) if path and resume is None else None
            for name, path in (("map_encoder_weights", config.map_encoder_weights), ("init", config.init))
        }
        self.info = {**info, **hashes}
        if resume is not None:
            self._restore(resume)
        self.features = self._cached_features()

    def _restore(self, payload: dict) -> None:
        """Continue the run in out_dir; `epochs` alone may grow (no schedule depends on it, so
        extending a finished run gives the weights of one that asked for more from the start)."""
        same_run = replace(payload["config"], epochs=self.config.epochs) == self.config
        if not same_run or payload["data_sha256"] != self.data_sha256:
            what = "configuration" if not same_run else "dataset"
            raise CheckpointError(f"{self.last}: a run with another {what}; use another output folder or remove it")
        if len(payload["history"]) > self.config.epochs:
            raise CheckpointError(f"{self.last}: the run has {len(payload['history'])} epochs already; --epochs must be at least that")
        self.model.load_state_dict(payload["model"])
        self.optimizer.load_state_dict(payload["optimizer"])
        self.scheduler.load_state_dict(payload["scheduler"])
        self.history, self.best = payload["history"], payload["best"]
        self.info = {**self.info, **payload["info"]}  # a run begun before a key existed gains it

    def _cached_features(self) -> dict[int, torch.Tensor]:
        if not self.model.frozen:
            return {}
        scenarios = self.train_set + self.val_set
        if len({s.index for s in scenarios}) < len(scenarios):
            raise ValueError("training and validation scenarios must have distinct indices (the map-feature cache keys on them)")
        with torch.no_grad():
            return {s.index: self.model.map_features(s.map) for s in scenarios}

    def _map_features(self, scenario: TrainingScenario) -> torch.Tensor:
        return self.features[scenario.index] if self.model.frozen else self.model.map_features(scenario.map)

    def _plan(self, scenarios: list[TrainingScenario], rng: np.random.Generator | None) -> list[tuple[TrainingScenario, np.ndarray]]:
        """(scenario, centres) batches; shuffled when `rng` is given."""
        order = rng.permutation(len(scenarios)) if rng is not None else range(len(scenarios))
        batches = []
        for k in order:
            centres = np.flatnonzero(has_partner(scenarios[k].canonical))
            if rng is not None:
                rng.shuffle(centres)
            size = self.config.batch_size
            batches += [(scenarios[k], centres[b : b + size]) for b in range(0, len(centres), size)]
        return batches

    def _loss(self, scenario: TrainingScenario, centres: np.ndarray, rng: np.random.Generator) -> torch.Tensor:
        p, c = scenario.canonical, self.config
        if p.teams is None:
            index, positive, lengths = sample_contexts(p.S, p.handle, centres, context_size(p.S, c.alpha), rng)
        else:
            batch = sample_team_contexts(*p.teams, centres, team_context_size(p.teams[0], c.alpha), rng)
            index, lengths = batch.index, batch.lengths
        features = self._map_features(scenario)
        if c.context_set == "all":
            e_centre, e_context = self.model.embeddings(features, p.vf, p.gf, torch.arange(p.gf.shape[1])[None])
            e_context = e_context[0][index]
        else:
            e_centre, e_context = self.model.embeddings(features, p.vf, p.gf, index, lengths)
        e_centre = e_centre[torch.from_numpy(centres)]
        if p.teams is not None:
            return negative_sampling_loss(tuple_scores(e_centre, e_context, batch.tuples), batch.positive, batch.count, c.tau)
        return negative_sampling_loss((e_context * e_centre[:, None]).sum(-1), positive, lengths, c.tau)

    def _epoch(self, epoch: int, progress) -> float:
        self.model.train()
        rng = np.random.default_rng([self.config.seed, TRAINING_STREAM, epoch])
        plan = self._plan(self.train_set, rng)
        total, centres_seen = 0.0, 0
        for done, (scenario, centres) in enumerate(plan, 1):
            loss = self._loss(scenario, centres, rng)
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            self.optimizer.step()
            total += loss.item() * len(centres)
            centres_seen += len(centres)
            if progress is not None:
                progress(epoch, done, len(plan))
        return total / centres_seen

    @torch.no_grad()
    def _validate(self) -> float:
        self.model.eval()
        rng = np.random.default_rng([self.config.seed, VALIDATION_STREAM])
        total, count = 0.0, 0
        for scenario, centres in self._plan(self.val_set, None):
            total += self._loss(scenario, centres, rng).item() * len(centres)
            count += len(centres)
        return total / count

    def run(self, progress) -> dict:
        start = time.perf_counter()
        for name, scenarios in (("training", self.train_set), ("validation", self.val_set)):
            if not any(has_partner(s.canonical).any() for s in scenarios):
                purpose = "learn" if name == "training" else "select the checkpoint"
                data = self.info.get("data", "the data")
                raise InputError(f"{data}: the {name} split has no scenario with a feasible pair (or triple): nothing to {purpose} from")
        self.out.mkdir(parents=True, exist_ok=True)
        for epoch in range(len(self.history), self.config.epochs):
            began = time.perf_counter()
            train_loss = self._epoch(epoch, progress)
            val_loss = self._validate()
            self.scheduler.step(val_loss)
            self.history.append(
                {
                    "epoch": epoch + 1,
                    "train_loss": train_loss,
                    "val_loss": val_loss,
                    "lr": self.optimizer.param_groups[0]["lr"],
                    "seconds": time.perf_counter() - began,
                }
            )
            if val_loss < self.best["val_loss"]:
                self.best = {"val_loss": val_loss, "epoch": epoch + 1}
                self._save_model()
            save_checkpoint(
                self.last,
                self.model,
                self.data_sha256,
                self._metrics(),
                optimizer=self.optimizer.state_dict(),
                scheduler=self.scheduler.state_dict(),
                history=self.history,
                best=self.best,
                info=self.info,
            )
            self._write_logs()
        summary = self._finish()
        return {**summary, "seconds": time.perf_counter() - start}

    def _metrics(self) -> dict:
        return {"best_val_loss": self.best["val_loss"], "best_epoch": self.best["epoch"], "epochs_done": len(self.history)}

    def _save_model(self, **extra) -> None:
        save_checkpoint(self.out / "model.pt", self.model, self.data_sha256, {**self._metrics(), **extra.pop("metrics", {})}, info=self.info, **extra)

    def _write_logs(self, final: dict | None = None) -> None:
        """metrics.csv and run.json every epoch; curves.png once training ends (a plot
        costs more than a small epoch)."""
        text = io.StringIO()
        writer = csv.DictWriter(text, fieldnames=METRIC_FIELDS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(self.history)
        write_text_atomic(self.out / "metrics.csv", text.getvalue())
        if final is not None:
            from cograsp_ms.ce.report import plot_curves

            plot_curves(self.history, self.out / "curves.png")
        write_json_atomic(
            self.out / "run.json",
            {
                "config": self.config.to_dict(),
                "data_sha256": self.data_sha256,
                "split_seed": self.config.split_seed,
                **self.info,
                "metrics": self._metrics(),
                "final": final,
                "history": self.history,
                "provenance": provenance(),
            },
        )

    def _finish(self) -> dict:
        """Best weights back in, the F1 threshold and metrics on validation into model.pt."""
        if self.best["epoch"] is None:
            raise InputError("the validation loss was never finite: no checkpoint to keep (lower the learning rate?)")
        best = read_checkpoint(self.out / "model.pt")
        self.model.load_state_dict(best["model"])
        if any(s.canonical.teams is not None for s in self.val_set):
            validation = {"threshold": None, "teams": "evaluate triples with `cograsp evaluate-teams --model`"}
        else:
            validation, _ = scenario_metrics(self.model.eval(), self.val_set)
        self._save_model(threshold=validation["threshold"], metrics={"validation": validation})
        self._write_logs(final={"validation": validation})
        return {
            "epochs": len(self.history),
            "best_val_loss": self.best["val_loss"],
            "best_epoch": self.best["epoch"],
            "threshold": validation["threshold"],
            "validation": validation,
            "out": str(self.out),
        }


def has_partner(p) -> np.ndarray:
    """(m,) bool: the centres the objective trains, those with a feasible partner (or, in a
    three-robot scenario, a feasible triple)."""
    return p.S.any(1) if p.teams is None else np.array([bool(d) for d in p.teams[0]], dtype=bool)


class EpochBars:
    """A `progress` for `train` that draws one tqdm bar per epoch (for a terminal)."""

    def __init__(self, epochs: int):
        self.epochs, self.bar, self.epoch = epochs, None, None

    def __call__(self, epoch: int, done: int, total: int) -> None:
        from tqdm import tqdm

        if epoch != self.epoch:
            self.close()
            self.bar, self.epoch = tqdm(total=total, desc=f"epoch {epoch + 1}/{self.epochs}", unit="batch"), epoch
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
