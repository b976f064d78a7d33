"""The CE model: objective, metrics, shapes, permutation equivariance, learning on a
separable toy set, reproducibility, resume, checkpoints, and one pass over a real smoke
dataset (train, evaluate, pretrain). Tiny widths and 32-px maps keep it fast."""

import itertools
import json
import shutil
from math import comb
from pathlib import Path

import numpy as np
import pytest
import torch
import torchvision
from conftest import TINY

from cograsp_ms.ce.checkpoint import CheckpointError, load_model, read_checkpoint
from cograsp_ms.ce.config import CEConfig, ConfigError
from cograsp_ms.ce.data import TrainingScenario, training_scenario
from cograsp_ms.ce.evaluate import evaluate_model
from cograsp_ms.ce.held_out import relative_to
from cograsp_ms.ce.loss import context_size, negative_sampling_loss, sample_contexts
from cograsp_ms.ce.metrics import auc_roc, best_f1_threshold, classification, passes_screens, random_topk, screened, topk_hits
from cograsp_ms.ce.networks import CEModel
from cograsp_ms.ce.ranking import rank, ranked_pairs
from cograsp_ms.ce.train import fit, train
from cograsp_ms.dataset.splits import load_split
from cograsp_ms.reasons import Reason

SHA = "0" * 64


def random_scenario(m: int, seed: int, handles: int = 5) -> TrainingScenario:
    """Candidates scattered around an object, S random and symmetric."""
    rng = np.random.default_rng(seed)
    handle = torch.from_numpy(rng.integers(0, handles, m))
    grasp = rng.uniform(-0.2, 0.2, (handles, 2))[handle.numpy()]
    angle = rng.uniform(-np.pi, np.pi, m)
    base = grasp + 0.1 * np.stack([np.cos(angle), np.sin(angle)], 1)
    G = np.concatenate([base, grasp, np.cos(angle)[:, None], np.sin(angle)[:, None]], 1)
    S = rng.random((m, m)) < 0.2
    S = (S | S.T) & (handle[:, None] != handle[None, :]).numpy()
    image = torch.rand(3, 32, 32, generator=torch.Generator().manual_seed(seed))
    V = torch.tensor([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
    return training_scenario(seed, image, V, torch.tensor(G, dtype=torch.float32), handle, torch.from_numpy(S))


def toy_scenario(seed: int, m: int = 12) -> tuple[TrainingScenario, tuple[int, int]]:
    """Separable: a square object with a handle per corner, candidates facing away from
    it, and exactly one feasible pair, the two candidates whose base yaw is 0."""
    rng = np.random.default_rng(seed)
    corners = rng.uniform(-0.5, 0.5, 2) + 0.1 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    handle = np.arange(m) % 4
    yaw = rng.uniform(0.6 * np.pi, 1.4 * np.pi, m)
    first = 2 * int(rng.integers(m // 2))
    pair = (first, first + 1)
    yaw[list(pair)] = 0.0
    base = corners[handle] - 0.12 * np.stack([np.cos(yaw), np.sin(yaw)], 1)
    G = np.concatenate([base, corners[handle], np.cos(yaw)[:, None], np.sin(yaw)[:, None]], 1)
    S = np.zeros((m, m), bool)
    S[pair], S[pair[::-1]] = True, True
    image = torch.rand(3, 32, 32, generator=torch.Generator().manual_seed(seed))
    V, G = torch.tensor(corners, dtype=torch.float32), torch.tensor(G, dtype=torch.float32)
    return training_scenario(seed, image, V, G, torch.from_numpy(handle), torch.from_numpy(S)), pair


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    """One torch thread, as training runs set for themselves: two threads on a busy
    two-core machine make every small forward pass ten times slower."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def weights(path) -> dict:
    return read_checkpoint(path)["model"]


def same_weights(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


# ---------------------------------------------------------------- configuration
def test_config_round_trip_is_strict():
    config = CEConfig(**TINY)
    assert CEConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    assert CEConfig().embed_dim == 44 and CEConfig().tau == 0.0615 and CEConfig().batch_size == 37
    with pytest.raises(ConfigError, match="unknown fields \\['dropout'\\]"):
        CEConfig.from_dict({**config.to_dict(), "dropout": 0.1})
    with pytest.raises(ConfigError, match="missing fields \\['tau'\\]"):
        CEConfig.from_dict({k: v for k, v in config.to_dict().items() if k != "tau"})
    with pytest.raises(ConfigError, match="map_encoder"):
        CEConfig(map_encoder="imagenet")


# ---------------------------------------------------------------- objective
def test_contexts_hold_every_partner_and_uniform_negatives():
    s = random_scenario(40, seed=1)
    S, handle = s.S.numpy(), s.handle.numpy()
    K = context_size(S, 1.1)
    assert K == int(np.ceil(1.1 * S.sum(1).max() - 1e-9))
    ten = np.zeros((12, 12), bool)
    ten[0, 1:11] = True
    assert context_size(ten, 1.1) == 11  # 1.1 * 10 is 11.000000000000002 in floats, and K is 11, not 12
    centres = np.flatnonzero(S.any(1))
    index, positive, lengths = sample_contexts(S, handle, centres, K, np.random.default_rng(0))
    for b, i in enumerate(centres):
        row = index[b, : lengths[b]].numpy()
        assert len(row) == K and len(set(row)) == K and list(row) == sorted(row)
        assert set(np.flatnonzero(S[i])) <= set(row) and i not in row and not (handle[row] == handle[i]).any()
        assert positive[b, : lengths[b]].numpy().tolist() == S[i, row].tolist()
    again = sample_contexts(S, handle, centres, K, np.random.default_rng(0))
    assert torch.equal(again[0], index)


def test_loss_is_the_papers_weighted_objective():
    scores = torch.tensor([[0.5, -0.2, 0.1, 0.0], [0.3, 0.9, -0.4, 0.7]], dtype=torch.float64)
    positive = torch.tensor([[True, False, False, False], [True, True, False, False]])
    lengths = torch.tensor([3, 4])
    tau = 0.0615
    p = torch.sigmoid(scores / tau)
    first = torch.log(p[0, 0]) + (1 / 2) * (torch.log(1 - p[0, 1]) + torch.log(1 - p[0, 2]))
    second = torch.log(p[1, 0]) + torch.log(p[1, 1]) + (2 / 2) * (torch.log(1 - p[1, 2]) + torch.log(1 - p[1, 3]))
    assert torch.allclose(negative_sampling_loss(scores, positive, lengths, tau), -(first + second) / 2, atol=1e-5)
    empty = negative_sampling_loss(scores[:1], torch.zeros(1, 4, dtype=torch.bool), lengths[:1], tau)
    assert empty.item() == 0.0


# ---------------------------------------------------------------- metrics
def test_random_baseline_is_the_exact_expectation():
    s = random_scenario(9, seed=2, handles=3)
    S, handle = s.S.numpy(), s.handle.numpy()
    pairs = [(i, j) for i, j in itertools.combinations(range(9), 2) if handle[i] != handle[j]]
    for k in (1, 3, 5):
        draws = list(itertools.combinations(pairs, k))
        brute = np.mean([any(S[i, j] for i, j in d) for d in draws])
        n, f = len(pairs), sum(S[i, j] for i, j in pairs)
        assert random_topk(S, handle, (k,))[k] == pytest.approx(brute) == pytest.approx(1 - comb(n - f, k) / comb(n, k))


def test_auc_threshold_and_classification_against_brute_force():
    rng = np.random.default_rng(3)
    p = np.round(rng.random(60), 1)  # ties on purpose
    y = rng.random(60) < 0.4
    pairs = [(a, b) for a in p[y] for b in p[~y]]
    assert auc_roc(p, y) == pytest.approx(np.mean([1.0 if a > b else 0.5 if a == b else 0.0 for a, b in pairs]))
    f1 = {t: classification(p, y, t)["f1"] for t in np.unique(p)}
    assert classification(p, y, best_f1_threshold(p, y))["f1"] == pytest.approx(max(f1.values()))
    c = classification(p, y, 0.5)
    assert c["accuracy"] == pytest.approx(np.mean((p >= 0.5) == y))


def test_ranked_pairs_are_distinct_oriented_and_skip_same_handle():
    A = np.array([[-np.inf, 0.9, 0.5], [-0.5, -np.inf, -np.inf], [0.6, -np.inf, -np.inf]])  # 1 and 2 share a handle
    assert ranked_pairs(A) == [(2, 0), (0, 1)]  # by the mean: 0.55 for {0, 2}, 0.2 for {0, 1}
    assert ranked_pairs(A, score="max") == [(0, 1), (2, 0)]
    assert ranked_pairs(A, k=1) == [(2, 0)]


# ---------------------------------------------------------------- networks
@pytest.mark.parametrize("m", [2, 3, 37, 500])
def test_affinity_shapes(m):
    model = CEModel(CEConfig(**TINY)).eval()
    s = random_scenario(m, seed=m, handles=min(m, 5))
    A = model.affinity(s.map, s.V, s.G, s.handle)
    same = s.handle[:, None] == s.handle[None, :]
    assert A.shape == (m, m) and torch.isneginf(A[same]).all() and torch.isfinite(A[~same]).all()
    assert (A[~same].abs() <= 1 + 1e-5).all()  # unit embeddings


def test_permuting_candidates_permutes_the_affinity():
    torch.manual_seed(0)
    model = CEModel(CEConfig(map_size=64)).eval()  # the real widths
    s = random_scenario(60, seed=4)
    perm = torch.from_numpy(np.random.default_rng(5).permutation(60))
    A = model.affinity(s.map, s.V, s.G, s.handle)
    B = model.affinity(s.map, s.V, s.G[perm], s.handle[perm])
    expected = A[perm][:, perm]
    finite = torch.isfinite(expected)
    assert torch.equal(torch.isfinite(B), finite) and torch.allclose(B[finite], expected[finite], atol=1e-6)


@pytest.mark.parametrize("grad", [False, True], ids=["compiled", "stepped"])
def test_padded_sequences_give_the_outputs_of_the_unpadded_ones(grad):
    from cograsp_ms.ce.recurrence import bigrus

    torch.manual_seed(0)
    gru = torch.nn.GRU(3, 4, batch_first=True, bidirectional=True)
    x = torch.randn(2, 6, 3)
    with torch.set_grad_enabled(grad):
        out = bigrus([gru], [x], [torch.tensor([6, 4])])[0]
        assert torch.allclose(out[1, :4], gru(x[1:, :4])[0][0], atol=1e-6) and (out[1, 4:] == 0).all()
        assert torch.allclose(out[0], gru(x[:1])[0][0], atol=1e-6)


def test_the_compiled_loop_gives_the_modules_outputs_over_a_ranking_length_sequence():
    from cograsp_ms.ce.recurrence import bigrus

    torch.manual_seed(0)
    gru = torch.nn.GRU(448, 128, batch_first=True, bidirectional=True)  # the context GRU's size, m = 450
    x = torch.randn(2, 450, 448)
    with torch.no_grad():
        assert torch.allclose(bigrus([gru], [x])[0], gru(x)[0], atol=1e-5)


def test_grus_stepped_together_give_the_outputs_and_gradients_of_the_modules():
    from cograsp_ms.ce.recurrence import _module, bigrus

    torch.manual_seed(0)
    grus = [torch.nn.GRU(i, 5, batch_first=True, bidirectional=True) for i in (3, 7)]
    xs = [torch.randn(2, 4, 3, requires_grad=True), torch.randn(2, 9, 7, requires_grad=True)]
    lengths = [None, torch.tensor([9, 5])]
    weights = [torch.randn(2, x.shape[1], 10) for x in xs]

    def run(fn):
        for g in grus:
            g.zero_grad()
        xs[0].grad = xs[1].grad = None
        outs = fn()
        sum((o * w).sum() for o, w in zip(outs, weights)).backward()
        return outs, [x.grad.clone() for x in xs], [p.grad.clone() for g in grus for p in g.parameters()]

    stepped = run(lambda: bigrus(grus, xs, lengths))
    reference = run(lambda: [_module(g, x, n) for g, x, n in zip(grus, xs, lengths)])
    for a, b in zip([t for group in stepped for t in group], [t for group in reference for t in group]):
        assert torch.allclose(a, b, atol=1e-5)


def test_the_recurrence_backward_matches_numerical_gradients():
    from cograsp_ms.ce.recurrence import _Recurrence

    g = torch.Generator().manual_seed(0)
    D, B, L, H = 3, 2, 5, 4
    inputs = [torch.randn(*shape, generator=g, dtype=torch.float64, requires_grad=True) for shape in ((D, B, L, 3 * H), (D, H, 3 * H), (D, 1, 3 * H))]
    assert torch.autograd.gradcheck(_Recurrence.apply, inputs)


# ---------------------------------------------------------------- learning
@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("toy")
    config = CEConfig(**TINY, epochs=6, lr=1e-2)
    summary = fit([toy_scenario(s)[0] for s in range(16)], [toy_scenario(s)[0] for s in range(100, 104)], out, config, SHA)
    return out, summary


def test_loss_falls(toy_run):
    out, summary = toy_run
    rows = [line.split(",") for line in (out / "metrics.csv").read_text().splitlines()[1:]]
    train_loss, val_loss = [float(r[1]) for r in rows], [float(r[2]) for r in rows]
    assert len(rows) == 6 and train_loss[-1] < 0.2 * train_loss[0] and val_loss[-1] < 0.2 * val_loss[0]
    assert summary["best_val_loss"] == min(val_loss)
    assert {"model.pt", "last.pt", "metrics.csv", "curves.png", "run.json"} <= {p.name for p in out.iterdir()}


def test_frozen_backbone_stays_as_initialised(toy_run):
    out, _ = toy_run
    checkpoint = read_checkpoint(out / "model.pt")
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(checkpoint["config"].seed)
        fresh = CEModel(checkpoint["config"]).state_dict()
    backbone = [k for k in fresh if k.startswith("backbone.")]
    assert backbone and all(torch.equal(fresh[k], checkpoint["model"][k]) for k in backbone)
    assert not all(torch.equal(fresh[k], checkpoint["model"][k]) for k in fresh if k.startswith("context."))


def test_scratch_encoder_and_sampled_contexts_train(tmp_path):
    scenarios = [toy_scenario(s)[0] for s in range(3)]
    config = CEConfig(**TINY, epochs=1, map_encoder="scratch", context_set="sampled")
    fit(scenarios[:2], scenarios[2:], tmp_path, config, SHA)
    trained = weights(tmp_path / "model.pt")
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(config.seed)
        fresh = CEModel(config).state_dict()
    assert not torch.equal(fresh["backbone.conv1.weight"], trained["backbone.conv1.weight"])


def test_trained_model_ranks_the_positive_pair_first(toy_run):
    out, _ = toy_run
    model, checkpoint = load_model(out / "model.pt")
    assert 0 < checkpoint["threshold"] < 1
    held_out = [toy_scenario(s) for s in range(200, 220)]
    first = [tuple(sorted(rank(model, s.map, s.V, s.G, s.handle, k=1)[0])) for s, _ in held_out]
    assert np.mean([f == pair for f, (_, pair) in zip(first, held_out)]) >= 0.9


class Interrupt(Exception):
    pass


def test_same_seed_same_weights_and_resume_after_interruption(tmp_path):
    scenarios = [toy_scenario(s)[0] for s in range(4)]
    config = CEConfig(**TINY, epochs=3, lr=1e-2, seed=7)
    fit(scenarios[:3], scenarios[3:], tmp_path / "a", config, SHA)
    fit(scenarios[:3], scenarios[3:], tmp_path / "b", config, SHA)
    assert same_weights(weights(tmp_path / "a" / "last.pt"), weights(tmp_path / "b" / "last.pt"))
    assert same_weights(weights(tmp_path / "a" / "model.pt"), weights(tmp_path / "b" / "model.pt"))

    def stop_in_second_epoch(epoch, done, total):
        if epoch == 1 and done == 2:
            raise Interrupt

    with pytest.raises(Interrupt):
        fit(scenarios[:3], scenarios[3:], tmp_path / "c", config, SHA, progress=stop_in_second_epoch)
    assert read_checkpoint(tmp_path / "c" / "last.pt")["metrics"]["epochs_done"] == 1
    summary = fit(scenarios[:3], scenarios[3:], tmp_path / "c", config, SHA)
    assert summary["epochs"] == 3
    assert same_weights(weights(tmp_path / "a" / "last.pt"), weights(tmp_path / "c" / "last.pt"))
    assert same_weights(weights(tmp_path / "a" / "model.pt"), weights(tmp_path / "c" / "model.pt"))

    fit(scenarios[:3], scenarios[3:], tmp_path / "e", CEConfig(**TINY, epochs=2, lr=1e-2, seed=7), SHA)
    assert fit(scenarios[:3], scenarios[3:], tmp_path / "e", config, SHA)["epochs"] == 3  # a finished run, extended
    assert same_weights(weights(tmp_path / "a" / "last.pt"), weights(tmp_path / "e" / "last.pt"))
    assert same_weights(weights(tmp_path / "a" / "model.pt"), weights(tmp_path / "e" / "model.pt"))
    with pytest.raises(CheckpointError, match="3 epochs already"):
        fit(scenarios[:3], scenarios[3:], tmp_path / "e", CEConfig(**TINY, epochs=2, lr=1e-2, seed=7), SHA)

    fit(scenarios[:3], scenarios[3:], tmp_path / "d", CEConfig(**TINY, epochs=1, lr=1e-2, seed=8), SHA)
    assert not same_weights(weights(tmp_path / "a" / "model.pt"), weights(tmp_path / "d" / "model.pt"))
    with pytest.raises(CheckpointError, match="another configuration"):
        fit(scenarios[:3], scenarios[3:], tmp_path / "d", config, SHA)


def test_unusable_checkpoints_raise_one_clear_error(tmp_path, toy_run):
    good = torch.load(toy_run[0] / "model.pt", weights_only=True)
    cases = {"garbage.pt": b"not a checkpoint", "truncated.pt": (toy_run[0] / "model.pt").read_bytes()[:5000]}
    for name, data in cases.items():
        (tmp_path / name).write_bytes(data)
    torch.save({"weights": torch.zeros(3)}, tmp_path / "foreign.pt")
    torch.save({**good, "config": {**good["config"], "dropout": 0.1}}, tmp_path / "newer.pt")
    torch.save({**good, "model": {k: v for k, v in good["model"].items() if "context" not in k}}, tmp_path / "partial.pt")
    for name in ("garbage.pt", "truncated.pt", "foreign.pt", "newer.pt", "partial.pt"):
        with pytest.raises(CheckpointError, match=name):
            load_model(tmp_path / name)
    assert issubclass(CheckpointError, ValueError)


# ---------------------------------------------------------------- a real dataset
@pytest.fixture
def smoke_file(smoke_dataset):
    return smoke_dataset[0]


def test_train_and_evaluate_on_a_smoke_dataset(smoke_file, tmp_path):
    import h5py

    # smoke holds two physical scenarios (twins at half turns), too few for twin-free parts;
    # paper seed 3: validation holds scenario 0, which has feasible pairs
    config = CEConfig(**TINY, epochs=2, split_seed=3, protocol="paper")
    summary = train(smoke_file, tmp_path / "run", config)
    assert summary["epochs"] == 2 and np.isfinite(summary["best_val_loss"]) and summary["seconds"] > 0
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    with h5py.File(smoke_file, "r") as f:
        assert run["data_sha256"] == f.attrs["content_sha256"]
    assert run["split_seed"] == 3 and run["split_sizes"] == {"train": 3, "val": 1, "test": 0, "buffer": 0}
    stored = read_checkpoint(tmp_path / "run" / "model.pt")["info"]["split"]
    assert stored["protocol"] == "paper" and sorted(stored["train"] + stored["val"]) == [0, 1, 2, 3]
    assert run["provenance"]["version"] and "torch" in run["provenance"]["dependencies"]
    with pytest.raises(ValueError, match="4 of its 4 scenarios .* are in what .*model.pt learnt from"):
        evaluate_model(smoke_file, tmp_path / "run" / "model.pt", split="all")  # it trained on 3, and on the twin of the 4th
    results = evaluate_model(smoke_file, tmp_path / "run" / "model.pt", split="all", out_dir=tmp_path / "report", include_seen=True)
    assert (
        results["seen_scenarios"] == 4 and evaluate_model(smoke_file, tmp_path / "run" / "model.pt", split="val")["seen_scenarios"] == 1
    )  # paper: a twin in training
    keys = {"top1", "top3", "top5", "random_top1", "random_top3", "random_top5", "accuracy", "precision", "recall", "f1", "auc", "threshold"}
    assert keys <= results.keys() and results["scenarios"] == 4 and results["topk_scenarios"] == 2 and results["scenarios_without_feasible"] == 2
    assert 0 <= results["random_top1"] <= results["random_top3"] <= results["random_top5"] <= 1
    assert "Table II" in (tmp_path / "report" / "report.md").read_text() and " of 4; 95 % CI" in (tmp_path / "report" / "report.md").read_text()
    assert results["intervals"]["top1"]["n"] == 2 and results["intervals"]["top1_all"]["n"] == 4
    assert (tmp_path / "report" / "pr.png").stat().st_size > 0 and 0 <= results["average_precision"] <= 1
    assert (tmp_path / "report" / "roc.png").stat().st_size > 0 and (tmp_path / "report" / "affinity.png").stat().st_size > 0
    with pytest.raises(ValueError, match="--split"):
        evaluate_model(smoke_file, tmp_path / "run" / "model.pt", split="validation")
    # the validation part as a split file names the very scenarios the checkpoint validated on
    from cograsp_ms.cli import main
    from cograsp_ms.dataset.splits import load_split

    assert (
        main(
            [
                "held-out",
                "--data",
                str(smoke_file),
                "--model",
                str(tmp_path / "run" / "model.pt"),
                "--part",
                "val",
                "--out",
                str(tmp_path / "val.json"),
                "--json",
            ]
        )
        == 0
    )
    with h5py.File(smoke_file, "r") as f:
        keys = [f["scenarios"][name].attrs["key"] for name in sorted(f["scenarios"])]
    assert [s.key() for s in load_split(tmp_path / "val.json").scenarios] == [keys[k] for k in stored["val"]]
    empty = ["held-out", "--data", str(smoke_file), "--model", str(tmp_path / "run" / "model.pt"), "--out", str(tmp_path / "test.json")]
    assert main(empty) == 2 and not (tmp_path / "test.json").exists()  # this split has no test part


def test_train_takes_its_config_from_a_file_and_flags_and_records_the_resolved_one(smoke_file, tmp_path):
    from cograsp_ms.ce.cli import config_file
    from cograsp_ms.cli import main

    (tmp_path / "config.json").write_text(json.dumps({**TINY, "split_seed": 3, "protocol": "paper", "lr": 0.5, "alpha": 1.3}))
    argv = ["train", "--data", str(smoke_file), "--out", str(tmp_path / "run"), "--epochs", "1", "--config", str(tmp_path / "config.json")]
    assert main([*argv, "--lr", "0.002", "--batch-size", "3", "--json"]) == 0
    config = json.loads((tmp_path / "run" / "run.json").read_text())["config"]
    assert config["lr"] == 0.002 and config["batch_size"] == 3 and config["epochs"] == 1  # the flags win over the file
    assert config["alpha"] == 1.3 and config["embed_dim"] == TINY["embed_dim"] and config["protocol"] == "paper"
    assert config["tau"] == CEConfig().tau  # neither file nor flag: the default
    (tmp_path / "typo.json").write_text(json.dumps({"learning_rate": 0.1}))
    with pytest.raises(ValueError, match="typo.json: learning_rate: not a CEConfig field"):
        config_file(str(tmp_path / "typo.json"))


def test_pretrained_map_encoder_loads_into_torchvision_and_the_ce_model(smoke_file, tmp_path):
    from cograsp_ms.ce.config import PretrainConfig
    from cograsp_ms.ce.pretrain import pretrain

    summary = pretrain(
        smoke_file,
        tmp_path / "encoder.pt",
        PretrainConfig(epochs=1, batch_size=2, map_size=64, raster_size=16, split_seed=3, protocol="paper", threads=1),
    )
    assert summary["train_scenarios"] == 3 and set(summary["val_iou"]) == {"walls", "tables", "object"}
    assert len(json.loads((tmp_path / "encoder.pt.json").read_text())["trained_on"]) == 3
    state = torch.load(tmp_path / "encoder.pt", weights_only=True)
    torchvision.models.resnet18(weights=None).load_state_dict(state)
    model = CEModel(CEConfig(**{**TINY, "map_size": 64}, map_encoder_weights=str(tmp_path / "encoder.pt")))
    assert torch.equal(model.backbone.conv1.weight, state["conv1.weight"]) and not model.backbone.conv1.weight.requires_grad
    with pytest.raises(ValueError, match="--map-encoder-weights"):
        CEModel(CEConfig(**TINY, map_encoder_weights=str(tmp_path / "encoder.pt.json")))


def test_an_encoder_that_saw_held_out_maps_is_refused_in_one_line(smoke_file, tmp_path):
    """An encoder pretrained on another split of the same data (paper, seed 3: scenarios
    1-3) saw the validation scenario of a paper run with seed 0; under twin-free its maps
    hold twins of every held-out scenario. Both runs are refused, naming the file, before
    anything is written, and so is a run at another map size than the encoder's; the
    encoder's own split trains."""
    import subprocess
    import sys

    from cograsp_ms.ce.config import PretrainConfig
    from cograsp_ms.ce.pretrain import pretrain

    encoder = tmp_path / "encoder.pt"
    pretrain(smoke_file, encoder, PretrainConfig(epochs=1, batch_size=2, map_size=64, raster_size=16, split_seed=3, protocol="paper", threads=1))
    small = {**TINY, "map_size": 64, "epochs": 1, "map_encoder_weights": str(encoder), "protocol": "paper"}
    with pytest.raises(ValueError, match="encoder.pt: trained on scenarios this run holds out"):
        train(smoke_file, tmp_path / "run0", CEConfig(**small, split_seed=0))
    assert not (tmp_path / "run0").exists()
    with pytest.raises(ValueError, match="encoder.pt: pretrained at map size 64, this run's --map-size is 32"):
        train(smoke_file, tmp_path / "run32", CEConfig(**{**small, "map_size": 32}, split_seed=3))
    assert not (tmp_path / "run32").exists()
    train(smoke_file, tmp_path / "run3", CEConfig(**small, split_seed=3))
    cli = [
        sys.executable,
        "-m",
        "cograsp_ms.cli",
        "train",
        "--data",
        str(smoke_file),
        "--out",
        str(tmp_path / "cli"),
        "--map-encoder-weights",
        str(encoder),
        "--protocol",
        "paper",
        "--split-seed",
        "0",
        "--epochs",
        "1",
    ]
    done = subprocess.run(cli, capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and "encoder.pt" in done.stderr
    (tmp_path / "encoder.pt.json").unlink()
    with pytest.raises(ValueError, match="encoder.pt: no record of the scenarios it learnt from"):
        train(smoke_file, tmp_path / "run4", CEConfig(**small, split_seed=3))


def test_a_run_started_from_a_checkpoint_keeps_its_weights_and_what_it_saw(toy_run, smoke_file, tmp_path):
    """--init: the run starts from the checkpoint's weights (a learning rate too small to
    move them leaves them there) and records what the checkpoint saw beside its own training
    part. A checkpoint with no record, one that saw this run's held-out part
    and one of another architecture are refused before anything is written; the command
    line takes the checkpoint's architecture."""
    import shutil
    import subprocess
    import sys
    from dataclasses import replace

    from cograsp_ms.dataset.identity import dataset_identities, split_identities
    from cograsp_ms.dataset.splits import load_split
    from cograsp_ms.provenance import file_sha256

    start = tmp_path / "toy.pt"
    shutil.copy(toy_run[0] / "model.pt", start)
    config = CEConfig(**TINY, epochs=1, lr=1e-12, split_seed=3, protocol="paper", init=str(start))
    with pytest.raises(ValueError, match="toy.pt: no record of the scenarios it learnt from"):
        train(smoke_file, tmp_path / "unrecorded", config)
    hall = split_identities(load_split("teams"))[0]
    (tmp_path / "toy.pt.json").write_text(json.dumps({"trained_on": [hall.to_list()]}))
    train(smoke_file, tmp_path / "tuned", config)
    tuned, toy = read_checkpoint(tmp_path / "tuned" / "model.pt"), read_checkpoint(start)["model"]
    assert all(torch.allclose(tuned["model"][k], v, atol=1e-6) for k, v in toy.items())
    fresh = CEModel(replace(config, init=None)).state_dict()
    assert not torch.allclose(fresh["centre.out.0.weight"], toy["centre.out.0.weight"], atol=1e-3)  # trained: not a fresh start
    smoke = [tuple(i.to_list()) for i in dataset_identities(smoke_file)]  # paper seed 3 trains on 1-3 and validates on 0
    assert set(map(tuple, tuned["info"]["seen"])) == set(smoke[1:]) | {tuple(hall.to_list())}
    assert tuned["config"].init == str(start) and tuned["info"]["init_sha256"] == file_sha256(start)
    with pytest.raises(ValueError, match="model.pt: trained on scenarios this run holds out"):  # seed 0 validates on 3
        train(smoke_file, tmp_path / "again", replace(config, init=str(tmp_path / "tuned" / "model.pt"), split_seed=0))
    with pytest.raises(CheckpointError, match="toy.pt: its map_size is 32, this run's 64"):
        train(smoke_file, tmp_path / "wider", replace(config, map_size=64))
    assert not {"unrecorded", "again", "wider"} & {p.name for p in tmp_path.iterdir()}
    cli = [sys.executable, "-m", "cograsp_ms.cli", "train", "--data", str(smoke_file), "--out", str(tmp_path / "cli"), "--init", str(start)]
    done = subprocess.run([*cli, "--epochs", "1", "--protocol", "paper", "--split-seed", "3", "--json"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    run = json.loads((tmp_path / "cli" / "run.json").read_text())["config"]
    assert run["init"] == str(start) and {k: run[k] for k in TINY if k != "threads"} == {k: v for k, v in TINY.items() if k != "threads"}


def test_version_1_checkpoints_read_as_the_paper_protocol_and_earlier_ones_as_started_from_scratch():
    from pathlib import Path

    models = Path(__file__).resolve().parents[1] / "assets" / "models"
    payload = read_checkpoint(models / "ce_train_quarter.pt")
    assert payload["version"] == 1 and payload["config"].protocol == "paper" and payload["config"].init is None
    payload = read_checkpoint(models / "ce_twin-free.pt")
    assert payload["version"] == 2 and payload["config"].protocol == "twin-free" and payload["config"].init is None


def test_record_seen_names_a_split_once(toy_run, tmp_path, capsys):
    """record-seen: the record of weights made before records existed; one they have already
    is kept unless --overwrite."""
    import shutil

    from cograsp_ms.cli import main

    shutil.copy(toy_run[0] / "model.pt", tmp_path / "toy.pt")
    argv = ["record-seen", "--weights", str(tmp_path / "toy.pt"), "--seen-split", "smoke", "--json"]
    assert main(argv) == 0 and len(json.loads((tmp_path / "toy.pt.json").read_text())["trained_on"]) == 4
    assert main(argv) == 2 and "toy.pt: it has a record already (toy.pt.json)" in capsys.readouterr().err
    assert main([*argv, "--overwrite"]) == 0


def test_every_number_and_string_of_the_config_has_a_train_flag():
    from dataclasses import fields

    from cograsp_ms.ce.cli import _config_overrides
    from cograsp_ms.cli import build_parser

    args = build_parser().parse_args(
        ["train", "--data", "d.h5", "--out", "o", "--batch-size", "8", "--lr", "0.001", "--context-set", "sampled", "--protocol", "unseen-table"]
    )
    assert _config_overrides(args) == {"batch_size": 8, "lr": 0.001, "context_set": "sampled", "protocol": "unseen-table"}
    flags = {a.dest for a in build_parser()._subparsers._group_actions[0].choices["train"]._actions}
    assert {f.name for f in fields(CEConfig)} - flags == set()
    fractions = build_parser().parse_args(["train", "--data", "d.h5", "--out", "o", "--split-fractions", "0.6", "0.3", "0.1"])
    assert _config_overrides(fractions) == {"split_fractions": (0.6, 0.3, 0.1)}


def test_screened_topk_ranks_only_the_pairs_that_pass_the_planners_screens():
    s = random_scenario(9, seed=2, handles=3)
    S, handle = s.S.numpy().astype(bool), s.handle.numpy()
    rng = np.random.default_rng(4)
    A = rng.normal(size=(9, 9))
    blocked = {0, 4}  # candidates that cannot carry the object alone
    reason = np.full((9, 9), Reason.NO_PATH.code, dtype=np.int8)
    for i, j in itertools.product(range(9), range(9)):
        if handle[i] == handle[j]:
            reason[i, j] = Reason.SAME_HANDLE.code
        elif i in blocked or j in blocked:
            reason[i, j] = Reason.SINGLE_ROBOT_BLOCKED.code
            S[i, j] = False
        elif S[i, j]:
            reason[i, j] = Reason.OK.code
    kept = [(i, j) for i, j in itertools.combinations(range(9), 2) if handle[i] != handle[j] and not {i, j} & blocked]
    best = sorted(kept, key=lambda p: -(A[p] + A[p[::-1]]) / 2)
    for k in (1, 3, 5):
        assert topk_hits(screened(A, reason), S, (k,))[k] == any(S[p] for p in best[:k])
        n, f = len(kept), sum(bool(S[p]) for p in kept)
        assert random_topk(S, handle, (k,), allowed=passes_screens(reason))[k] == pytest.approx(1 - comb(n - f, k) / comb(n, k))


def test_a_held_out_split_names_its_own_spec_files_relative_to_itself(tmp_path):
    """`cograsp held-out` names a scenario's spec files relative to the split it writes and
    keeps shipped names: the folder holding both can move (another checkout, another
    machine's mount) and the split still loads the same scenarios."""
    tutorial = Path(__file__).resolve().parents[1] / "docs" / "tutorial"
    specs = tmp_path / "lab" / "specs"
    specs.mkdir(parents=True)
    for name in ("workshop.json", "shelf_board.json"):
        shutil.copy(tutorial / name, specs / name)
    groups = [
        {"scenes": [str(specs / "workshop.json")], "objects": [str(specs / "shelf_board.json")], "tables": [1], "yaws": 12, "yaw_indices": [3]},
        {"scenes": ["lab"], "objects": ["lab_bar"], "tables": [0], "yaws": 24, "yaw_indices": [0]},
    ]
    out = tmp_path / "lab" / "splits" / "test.json"
    out.parent.mkdir()
    split = relative_to({"name": "test", "groups": groups}, out.parent)
    assert split["groups"][0]["scenes"] == ["../specs/workshop.json"] and split["groups"][1]["objects"] == ["lab_bar"]
    out.write_text(json.dumps(split))
    shutil.move(tmp_path / "lab", tmp_path / "moved")
    scenarios = load_split(str(tmp_path / "moved" / "splits" / "test.json")).scenarios
    assert [Path(s.scene).resolve() for s in scenarios[:1]] == [(tmp_path / "moved" / "specs" / "workshop.json").resolve()]
    assert [Path(s.object).resolve() for s in scenarios[1:]] == [(tutorial.parents[1] / "assets" / "objects" / "lab_bar.json").resolve()]
