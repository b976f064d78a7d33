"""`cograsp evaluate-teams`: three-robot scenarios, the CE model's triples against random.

Per scenario of a split: the task's map image, the grasp candidates, and every unordered
triple on three different handles labelled by the planner (FeasibilityOracle.label_triples:
exhaustive, so the random baseline is exact). Each policy orders the triples:
- `ce`: the checkpoint's ranking (team_ranking.py: the paper's N-robot affinity, from the
  same networks that score pairs);
- `ce_screened`: the same less the triples the planner's screens rule out without a
  search (reasons.SCREENS: a shared handle, bases that overlap, grasps that cannot hold
  the object, a candidate that cannot carry it alone), as `ce_screened` does for pairs;
- `random`: a uniform order, seeded per scenario.
Offline top-k: a feasible triple among the policy's first k (for random, its exact
expectation 1 - C(n - f, k) / C(n, k) as well, over all triples and over the screened ones). With `physics`, success@k as the pair
protocol counts it: the policy's triples are tried in order, an infeasible one a failed
attempt, a feasible one executed in full physics, until one carries the object or max(k)
attempts are spent. Scenarios without a feasible triple count for neither.

Scenarios run in this process, on `workers` processes or as Ray tasks (run.run_jobs, as
`cograsp evaluate` spreads them). Episodes stream to OUT/episodes.jsonl
(evaluation/episodes.py), one per (scenario, policy): a rerun of the same command skips the
ones on file. A scenario's triple labels (minutes
of planning) are kept in LABELS/NNNNNN.npz (default OUT/labels), so evaluating another
checkpoint on the same split with the same LABELS plans nothing again; a file is reused
only for the same scenario, spec files, planner configuration and code (version and a digest
of the package source: an edit, committed or not, relabels; a docs commit does not).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from cograsp_ms.ce.metrics import random_hit_probability
from cograsp_ms.evaluation.episodes import EpisodeStore
from cograsp_ms.evaluation.run import run_jobs
from cograsp_ms.provenance import file_sha256, provenance, scenario_info, source_sha256
from cograsp_ms.reasons import SCREENS
from cograsp_ms.stats import rate
from cograsp_ms.writing import atomic_output

POLICIES = ("ce", "ce_screened", "random")
EPISODES = "episodes.jsonl"


@dataclass(frozen=True)
class TeamSettings:
    model: str
    ks: tuple[int, ...] = (1, 3, 5)
    seed: int = 0
    physics: bool = False
    team_swing: bool = False
    """Plan with `PlannerConfig.team_swing` (--team-swing): triples that must flex are labelled too."""

    def comparable(self, split) -> dict:
        return {
            "split": split.name,
            "split_sha256": split.sha256,
            "model_sha256": file_sha256(self.model),
            **{k: v for k, v in asdict(self).items() if k != "model"},
            "ks": list(self.ks),
        }


def policy_orders(model, image: np.ndarray, oracle, triples: np.ndarray, k: int, seed) -> dict[str, list[tuple[int, ...]]]:
    """Each policy's first k triples (sorted indices) of the labelled `triples` of the
    oracle's scenario."""
    import torch

    from cograsp_ms.ce.team_ranking import ranked_triples
    from cograsp_ms.dataset.record import model_inputs

    V, G, handle = model_inputs(oracle.scenario, oracle.candidates)
    image = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1)
    with torch.inference_mode():
        A = model.affinity(image, torch.from_numpy(V), torch.from_numpy(G), torch.from_numpy(handle))
    rng = np.random.default_rng(seed)
    shuffled = triples[rng.permutation(len(triples))[:k]]
    return {
        "ce": ranked_triples(A.numpy(), k),
        "ce_screened": _screened(A.numpy(), oracle.planner, k),
        "random": [tuple(int(v) for v in t) for t in shuffled],
    }


def _screened(A: np.ndarray, planner, k: int) -> list[tuple[int, ...]]:
    """The first k of the CE's triples that pass the planner's screens: ever longer prefixes
    of the ranking, each screened (a screen costs microseconds, the ranking milliseconds)."""
    from cograsp_ms.ce.team_ranking import ranked_triples

    depth = 8 * k
    while True:
        ranked = ranked_triples(A, depth)
        passing = [t for t in ranked if planner.screen(*t) is None]
        if len(passing) >= k or len(ranked) < depth:
            return passing[:k]
        depth *= 4


def labelled_triples(oracle, path: Path):
    """The TeamLabels of every triple of the oracle's scenario (`seconds`: what planning them
    took), from `path` where it holds this scenario's under this planner and this source
    code, else planned and kept there."""
    from cograsp_ms.oracle import TeamLabels

    made = oracle.planner.provenance
    code = {"version": made.get("version"), "source_sha256": source_sha256()}
    stamp = json.dumps({"scenario": scenario_info(oracle.scenario), "planner": made["planner_config"], "code": code}, sort_keys=True)
    if path.exists():
        with np.load(path) as kept:
            if str(kept["stamp"]) == stamp:
                return TeamLabels(oracle.candidates, kept["triples"], kept["codes"], float(kept["seconds"]))
    labels = oracle.label_triples()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, triples=labels.triples, codes=labels.codes, seconds=labels.seconds, stamp=np.array(stamp))
    return labels


_renderer = None


@lru_cache(maxsize=2)
def _model(path: str):
    from cograsp_ms.ce.checkpoint import load_model

    return load_model(path)[0]


def evaluate_scenario(index: int, entry, settings: TeamSettings, labels_dir: Path) -> list[dict]:
    """The episodes of one split scenario, one per policy (any worker runs it: the model
    and the map renderer are loaded once per process)."""
    global _renderer
    from cograsp_ms.dataset.record import MapRenderer
    from cograsp_ms.execution import execute_plan
    from cograsp_ms.oracle import FeasibilityOracle
    from cograsp_ms.planning.planner import FAST

    _renderer = _renderer or MapRenderer()
    model = _model(settings.model)

    oracle = FeasibilityOracle(entry.load(), replace(FAST, team_swing=settings.team_swing))
    labels = labelled_triples(oracle, labels_dir / f"{index:06d}.npz")
    feasible = {tuple(int(v) for v in t) for t in labels.triples[labels.feasible]}
    n, f, k_max = len(labels.triples), len(feasible), max(settings.ks)
    screened = int(np.sum(~np.isin(labels.codes, [r.code for r in SCREENS])))
    image = _renderer.render(entry)[0]
    orders = policy_orders(model, image, oracle, labels.triples, k_max, [settings.seed, index])
    common = dict(
        index=index,
        scenario=entry.key(),
        candidates=len(oracle.candidates),
        triples=n,
        feasible_triples=f,
        screened_triples=screened,
        reasons=labels.reasons(),
        label_seconds=labels.seconds,
    )
    episodes = []
    for policy in POLICIES:
        tried = orders[policy]
        hits = [t in feasible for t in tried]
        episode = dict(
            **common,
            policy=policy,
            tried=[list(t) for t in tried],
            offline={str(k): any(hits[:k]) for k in settings.ks},
            random_expected={str(k): random_hit_probability(n, f, k) for k in settings.ks},
            random_screened_expected={str(k): random_hit_probability(screened, f, k) for k in settings.ks},
        )
        if settings.physics:
            episode["attempts"] = _attempts(oracle, tried, execute_plan)
        episodes.append(episode)
    return episodes


def _attempts(oracle, tried, execute_plan) -> list[dict]:
    """The triples tried in order until one carries the object: planner verdict, and for a
    plan its execution's reason."""
    attempts = []
    for ids in tried:
        plan, reason = oracle.plan(*ids)
        attempt = {"triple": list(ids), "plan": str(reason)}
        if plan is not None:
            result, _ = execute_plan(oracle.scenario, tuple(oracle.candidates[k] for k in ids), plan)
            attempt.update(success=result.success, reason=str(result.reason), max_slip_m=result.max_slip_m)
        attempts.append(attempt)
        if attempt.get("success"):
            break
    return attempts


def evaluate_teams(
    split,
    out: str | Path,
    settings: TeamSettings,
    limit: int | None = None,
    progress=None,
    labels: str | Path | None = None,
    workers: int = 1,
    use_ray: bool = False,
    ray_address: str | None = None,
) -> dict:
    """Every scenario of `split` (the first `limit`), resumed from OUT/episodes.jsonl;
    triple labels kept in `labels` (default OUT/labels); `progress(done)` as scenarios end."""
    store = EpisodeStore(Path(out) / EPISODES, settings.comparable(split), provenance(settings=asdict(settings)))
    labels_dir = Path(labels or Path(out) / "labels").resolve()
    start = time.perf_counter()
    entries = list(enumerate(split.scenarios[:limit]))
    tasks = {i: (i, entry, settings, labels_dir) for i, entry in entries if not all((i, p) in store.done for p in POLICIES)}
    done = len(entries) - len(tasks)
    for episodes in run_jobs(evaluate_scenario, tasks, workers, use_ray, ray_address):
        for episode in episodes:
            store.append(episode)
        done += 1
        if progress is not None:
            progress(done)
    wanted = {i for i, _ in entries}
    return summarise([e for e in store.episodes if e["index"] in wanted], settings.ks, time.perf_counter() - start)


def summarise(episodes: list[dict], ks, seconds: float) -> dict:
    """Per policy over the scenarios with a feasible triple: offline top-k (and random's
    exact expectation), and success@k where physics ran."""
    counted = [e for e in episodes if e["feasible_triples"] > 0]
    out = {"scenarios": len({e["index"] for e in episodes}), "with_feasible_triple": len({e["index"] for e in counted}), "seconds": seconds}
    for policy in POLICIES:
        mine = [e for e in counted if e["policy"] == policy]
        entry = {f"top{k}": rate(sum(e["offline"][str(k)] for e in mine), len(mine)) for k in ks}
        if mine and "attempts" in mine[0]:
            entry.update({f"success@{k}": rate(sum(_succeeded_within(e["attempts"], k) for e in mine), len(mine)) for k in ks})
        out[policy] = entry
    random = [e for e in counted if e["policy"] == "random"]
    for name in ("random_expected", "random_screened_expected"):
        out[name] = {f"top{k}": float(np.mean([e[name][str(k)] for e in random])) if random else None for k in ks}
    out["feasible_fraction"] = float(np.mean([e["feasible_triples"] / e["triples"] for e in counted])) if counted else None
    return out


def _succeeded_within(attempts: list[dict], k: int) -> bool:
    return any(a.get("success") for a in attempts[:k])
