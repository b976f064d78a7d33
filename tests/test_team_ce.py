"""The CE model for teams of three: the exact top-k of triples, the N-robot objective over
tuples, and the offline evaluation of a checkpoint's triples against random."""

import json
import math

import numpy as np
import pytest
import torch
from conftest import TINY

from cograsp_ms.ce.loss import negative_sampling_loss
from cograsp_ms.ce.metrics import random_hit_probability
from cograsp_ms.ce.team_loss import partners, sample_team_contexts, team_context_size, tuple_scores
from cograsp_ms.ce.team_ranking import every_triple, ranked_triples
from cograsp_ms.dataset.splits import load_split
from cograsp_ms.evaluation.episodes import read_episodes
from cograsp_ms.evaluation.teams import TeamSettings, evaluate_teams
from cograsp_ms.policies.pair_policies import BUNDLED_MODEL
from cograsp_ms.reasons import Reason


def affinity(m: int, handles: int, seed: int, ties: bool) -> np.ndarray:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, m))
    A = np.round(A, 1) if ties else A
    handle = rng.integers(0, handles, m)
    A[handle[:, None] == handle[None, :]] = -np.inf
    return A


@pytest.mark.parametrize("m, handles", [(4, 3), (12, 4), (30, 10), (60, 20)])
def test_ranked_triples_are_the_exact_top_k_of_every_triple(m, handles):
    """Against the enumeration of all triples, ties (rounded scores) broken by index."""
    for seed in range(12):
        A = affinity(m, handles, seed, ties=seed % 2 == 0)
        triples, score = every_triple(A)
        order = sorted(range(len(score)), key=lambda n: (-score[n], tuple(triples[n])))
        for k in (1, 3, 5, 20):
            assert ranked_triples(A, k) == [tuple(int(v) for v in triples[n]) for n in order[:k]]


def test_ranked_triples_are_exact_at_m_150_scored_like_a_trained_model():
    """15 handles on a ring, opposite ones scored high as the bundled model scores them (many
    pairs score high, few triples do, so the handle bound screens most pairs out), in float32
    as the model gives A, in whole numbers so that sums are exact and ties straddle the k-th."""
    rng = np.random.default_rng(0)
    handle = np.arange(150) % 15
    angle = 2 * np.pi * handle / 15
    A = np.round(10 * (0.3 * rng.normal(size=(150, 150)) - np.cos(angle[:, None] - angle[None, :]))).astype(np.float32)
    A[handle[:, None] == handle[None, :]] = -np.inf
    triples, score = every_triple(A)
    order = np.lexsort((*triples.T[::-1], -score))
    for k in (1, 5, 50):
        assert ranked_triples(A, k) == [tuple(t) for t in triples[order[:k]].tolist()]


def test_a_triple_scores_the_mean_of_its_centres_n_robot_affinities():
    """Paper Sec. III-E: A(c, {j, k}) = (A[c, j] + A[c, k]) / 2; a triple is scored by the
    mean over its three choices of centre."""
    A = affinity(9, 9, 3, ties=False)
    triples, score = every_triple(A)
    a, b, c = triples[0]
    centred = [(A[x, y] + A[x, z]) / 2 for x, y, z in ((a, b, c), (b, a, c), (c, a, b))]
    assert score[0] == pytest.approx(np.mean(centred))


def test_team_contexts_hold_every_partner_tuple_and_uniform_infeasible_ones():
    rng = np.random.default_rng(0)
    m = 12
    triples = np.array([t for t in ((a, b, c) for a in range(m) for b in range(a + 1, m) for c in range(b + 1, m))])
    feasible = rng.random(len(triples)) < 0.1
    dc, bad = partners(triples, feasible, m)
    K = team_context_size(dc, 1.1)
    assert K == math.ceil(1.1 * max(len(d) for d in dc))
    centres = [c for c in range(m) if dc[c]]
    batch = sample_team_contexts(dc, bad, centres, K, np.random.default_rng(1))
    for row, c in enumerate(centres):
        n = int(batch.count[row])
        seq = batch.index[row, : batch.lengths[row]].tolist()
        assert seq == sorted(seq) and c not in seq
        named = [tuple(sorted((seq[p], seq[q]))) for p, q in batch.tuples[row, :n].tolist()]
        positive = batch.positive[row, :n].tolist()
        assert sorted(t for t, ok in zip(named, positive) if ok) == sorted(dc[c])
        assert all(t in bad[c] for t, ok in zip(named, positive) if not ok)
        assert n == min(K, len(dc[c]) + len(bad[c])) and len(set(named)) == n
        assert set(seq) == {j for t in named for j in t}


def test_the_team_objective_prefers_embeddings_that_score_feasible_tuples_higher():
    """tuple_scores is the mean of the two context embeddings dotted with the centre's, and
    the loss is lower when the positive tuples score high than when they score low."""
    g = torch.Generator().manual_seed(0)
    e_centre = torch.nn.functional.normalize(torch.randn(2, 8, generator=g), dim=-1)
    e_context = torch.nn.functional.normalize(torch.randn(2, 5, 8, generator=g), dim=-1)
    tuples = torch.tensor([[[0, 1], [2, 3], [1, 4]], [[0, 2], [3, 4], [0, 0]]])
    scores = tuple_scores(e_centre, e_context, tuples)
    assert scores[0, 1] == pytest.approx(float((e_context[0, 2] + e_context[0, 3]) / 2 @ e_centre[0]))
    positive = torch.tensor([[True, False, False], [True, False, False]])
    count = torch.tensor([3, 2])
    ranked = torch.tensor([[1.0, -1.0, -1.0], [1.0, -1.0, 0.0]])
    assert negative_sampling_loss(ranked, positive, count, 0.1) < negative_sampling_loss(-ranked, positive, count, 0.1)


def test_evaluate_teams_ranks_labelled_triples_and_resumes(team_split, tmp_path):
    split, _ = team_split
    settings = TeamSettings(model=str(BUNDLED_MODEL), ks=(1, 3))
    summary = evaluate_teams(split, tmp_path, settings)
    _, episodes, _ = read_episodes(tmp_path / "episodes.jsonl")
    assert [e["policy"] for e in episodes] == ["ce", "ce_screened", "random"] and summary["scenarios"] == 1
    ce, screened, random = episodes
    n, f = ce["triples"], ce["feasible_triples"]
    assert 0 < f <= n and summary["with_feasible_triple"] == 1
    assert random["random_expected"] == {str(k): random_hit_probability(n, f, k) for k in (1, 3)}
    assert random["random_screened_expected"] == {str(k): random_hit_probability(ce["screened_triples"], f, k) for k in (1, 3)}
    assert all(
        reason not in ("same_handle", "bases_overlap", "grasps_cannot_hold", "single_robot_blocked") for reason in _reasons(split, screened["tried"])
    )
    assert summary["random_expected"]["top1"] == pytest.approx(f / n)
    for episode in episodes:
        assert len(episode["tried"]) == 3 and all(a < b < c for a, b, c in episode["tried"])
        assert summary[episode["policy"]]["top1"]["k"] == int(episode["offline"]["1"])
    again = evaluate_teams(split, tmp_path, settings)  # everything on file: nothing recomputed
    assert read_episodes(tmp_path / "episodes.jsonl")[1] == episodes
    assert {k: v for k, v in again.items() if k != "seconds"} == {k: v for k, v in summary.items() if k != "seconds"}
    other = tmp_path / "other_seed"  # the labels are reused from the first run's folder, not planned again; on two processes
    rerun = evaluate_teams(split, other, TeamSettings(model=str(BUNDLED_MODEL), ks=(1, 3), seed=1), labels=tmp_path / "labels", workers=2)
    _, redone, _ = read_episodes(other / "episodes.jsonl")
    assert [e["label_seconds"] for e in redone] == [e["label_seconds"] for e in episodes] and rerun["random_expected"] == summary["random_expected"]


def _reasons(split, triples) -> list[str]:
    from cograsp_ms.oracle import FeasibilityOracle

    oracle = FeasibilityOracle(split.scenarios[0].load())
    return [str(oracle.planner.screen(*t) or "passes") for t in triples]


def toy_team(seed: int, m: int = 12):
    """Separable: a square object with a handle per corner, candidates facing away from it,
    and exactly one feasible triple, the three candidates (on three handles) whose base yaw is 0."""
    from cograsp_ms.ce.data import training_scenario
    from cograsp_ms.oracle import eligible_triples
    from cograsp_ms.reasons import Reason

    rng = np.random.default_rng(seed)
    corners = rng.uniform(-0.5, 0.5, 2) + 0.1 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    handle = np.arange(m) % 4
    yaw = rng.uniform(0.6 * np.pi, 1.4 * np.pi, m)
    first = 4 * int(rng.integers(m // 4))
    team = (first, first + 1, first + 2)
    yaw[list(team)] = 0.0
    base = corners[handle] - 0.12 * np.stack([np.cos(yaw), np.sin(yaw)], 1)
    G = np.concatenate([base, corners[handle], np.cos(yaw)[:, None], np.sin(yaw)[:, None]], 1)
    triples = eligible_triples(handle)
    codes = np.where([tuple(t) == team for t in triples.tolist()], Reason.OK.code, Reason.NO_PATH.code).astype(np.int8)
    image = torch.rand(3, 32, 32, generator=torch.Generator().manual_seed(seed))
    V, G = torch.tensor(corners, dtype=torch.float32), torch.tensor(G, dtype=torch.float32)
    S = torch.zeros(m, m, dtype=torch.bool)
    return training_scenario(seed, image, V, G, torch.from_numpy(handle), S, teams=(triples, codes)), team


def test_the_team_objective_trains_the_networks_to_rank_the_feasible_triple_first(tmp_path):
    from cograsp_ms.ce.checkpoint import load_model
    from cograsp_ms.ce.config import CEConfig
    from cograsp_ms.ce.train import fit

    config = CEConfig(**TINY, epochs=6, lr=1e-2)
    fit([toy_team(s)[0] for s in range(16)], [toy_team(s)[0] for s in range(100, 104)], tmp_path, config, "0" * 64)
    rows = [line.split(",") for line in (tmp_path / "metrics.csv").read_text().splitlines()[1:]]
    assert float(rows[-1][1]) < 0.2 * float(rows[0][1])
    model, checkpoint = load_model(tmp_path / "model.pt")
    assert checkpoint["threshold"] is None
    held_out = [toy_team(s) for s in range(200, 220)]
    first = [ranked_triples(model.affinity(s.map, s.V, s.G, s.handle).numpy(), 1)[0] for s, _ in held_out]
    assert np.mean([f == team for f, (_, team) in zip(first, held_out)]) >= 0.9


def test_kept_triple_labels_are_reused_until_the_source_changes(tmp_path, monkeypatch):
    """evaluate-teams' label files: reused for the same scenario, planner configuration and
    code; an edit to the package's source (committed or not) plans them again."""
    from types import SimpleNamespace

    from cograsp_ms.evaluation import teams
    from cograsp_ms.oracle import TeamLabels
    from cograsp_ms.planning.planner import FAST
    from cograsp_ms.provenance import provenance

    scenario = load_split("smoke").scenarios[0].load()
    planned = []

    def label_triples():
        planned.append(1)
        return TeamLabels([], np.array([[0, 1, 2]], dtype=np.int32), np.array([Reason.OK.code], dtype=np.int8), 1.5)

    oracle = SimpleNamespace(
        scenario=scenario, planner=SimpleNamespace(provenance=provenance(planner_config=FAST)), candidates=[], label_triples=label_triples
    )
    path = tmp_path / "000000.npz"
    for _ in range(2):
        assert teams.labelled_triples(oracle, path).seconds == 1.5
    assert len(planned) == 1
    monkeypatch.setattr(teams, "source_sha256", lambda: "an edited package")
    teams.labelled_triples(oracle, path)
    assert len(planned) == 2


def test_a_three_robot_dataset_holds_each_scenarios_labelled_triples(team_split, tmp_path):
    """generate --robots 3: the triples (a uniform sample where there are more than asked
    for) and their reasons beside the pair arrays, hashed, and read back as the team
    objective's context tuples."""
    import h5py

    from cograsp_ms.ce.data import load_scenarios
    from cograsp_ms.dataset import store
    from cograsp_ms.dataset.generate import GenerateOptions, generate
    from cograsp_ms.dataset.info import describe
    from cograsp_ms.oracle import FeasibilityOracle, eligible_triples

    split, _ = team_split
    summary = generate(split, tmp_path / "teams.h5", GenerateOptions(workers=1, teams=20))
    with h5py.File(tmp_path / "teams.h5", "r") as f:
        assert json.loads(f.attrs["planner_config"]) and f.attrs["robots"] == 3 and f.attrs["team_labels"] == 20
        group = f["scenarios/000000"]
        triples, codes = group["triples"][()], group["triple_reason"][()]
        group_arrays = {name: group[name][()] for name in store.ARRAYS}
    oracle = FeasibilityOracle(split.scenarios[0].load())
    every = {tuple(t) for t in eligible_triples(np.array([c.handle for c in oracle.candidates])).tolist()}
    assert len(every) > 20 and len(triples) == 20 and {tuple(t) for t in triples.tolist()} <= every
    assert [Reason.from_code(c) for c in codes] == [oracle.plan(*t)[1] for t in triples.tolist()]
    record = {name: group_arrays[name] for name in store.ARRAYS}
    assert store.content_sha256([{**record, "triples": triples, "triple_reason": codes}]) == summary["content_sha256"]
    assert store.content_sha256([record]) != summary["content_sha256"]  # the triples are hashed, after the pair arrays
    info = describe(tmp_path / "teams.h5", verify=True)
    assert info["triples"] == 20 and info["feasible_triples"] == int(np.isin(codes, [Reason.OK.code]).sum())
    (scenario,) = load_scenarios(tmp_path / "teams.h5", [0])
    dc, bad = scenario.canonical.teams
    assert sum(map(len, dc)) == 3 * int(np.isin(codes, [Reason.OK.code]).sum()) and sum(map(len, bad)) == 3 * 20 - sum(map(len, dc))


def test_an_exported_map_encoder_gives_the_checkpoints_features_and_names_what_it_saw(tmp_path):
    """export-encoder: the frozen ResNet18 of a CE checkpoint, for a three-robot run; its
    record names the seen split's scenarios, so a run holding one out refuses it."""
    from cograsp_ms.ce.checkpoint import load_model
    from cograsp_ms.ce.config import CEConfig
    from cograsp_ms.ce.networks import CEModel
    from cograsp_ms.ce.pretrain import export_encoder
    from cograsp_ms.ce.seen import check_unseen, seen_identities
    from cograsp_ms.dataset.identity import split_identities
    from cograsp_ms.errors import InputError

    seen = load_split("smoke")
    export_encoder(BUNDLED_MODEL, tmp_path / "encoder.pt", seen)
    bundled, _ = load_model(BUNDLED_MODEL)
    size = bundled.config.map_size
    assert json.loads((tmp_path / "encoder.pt.json").read_text())["config"] == {"map_size": size}  # what train.py checks a run against
    fresh = CEModel(CEConfig(map_size=size, map_encoder_weights=str(tmp_path / "encoder.pt"))).eval()
    image = torch.rand(3, 224, 224, generator=torch.Generator().manual_seed(0))
    assert torch.allclose(fresh.map_features(image), bundled.eval().map_features(image), atol=1e-3)
    recorded = seen_identities(tmp_path / "encoder.pt", "--map-encoder-weights")
    check_unseen(recorded, split_identities(load_split("teams")), "twin-free", "encoder.pt", "--map-encoder-weights")  # never saw a hall
    with pytest.raises(InputError, match="encoder.pt: trained on scenarios this run holds out"):
        check_unseen(recorded, split_identities(seen)[:1], "twin-free", "encoder.pt", "--map-encoder-weights")
