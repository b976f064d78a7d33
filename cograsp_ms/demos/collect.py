"""`cograsp demos`: a split's scenarios turned into demonstration files.

Per scenario, in split order: its grasp candidates, the pair policy's order (the
evaluation's policies, policies/pair_policies.py; random by default, seeded per
scenario), each pair planned in that order and the first `per_scenario` feasible ones
executed in full physics and recorded (episode.py) into the journal (journal.py); once
every scenario is in, the trajectory files are assembled (files.py). Same command after
a kill: it goes on where it stopped. Same split, seed and settings: the same files, byte
for byte, for any worker count or number of interruptions.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path

import numpy as np

from cograsp_ms import __version__, worker_pool
from cograsp_ms.dataset.splits import Split
from cograsp_ms.dataset.store import settings_difference
from cograsp_ms.demos import episode
from cograsp_ms.demos.actions import ACTION_LAYOUT
from cograsp_ms.demos.files import write_trajectories
from cograsp_ms.demos.journal import Journal
from cograsp_ms.planning.planner import FAST
from cograsp_ms.provenance import code_info, dependency_versions, file_sha256
from cograsp_ms.specs import SpecError

MAX_PLANS = 2000
"""Pairs of a policy's order planned per scenario at most (an order may be endless)."""
KEPT, FAILED = "trajectory", "failed"
"""Stems of the files of successful and (with keep_failed) failed episodes."""


@dataclass(frozen=True)
class DemoOptions:
    policy: str = "random"
    """A policy spec as `cograsp evaluate` takes it (ce, random, brute_force, oracle, MODULE:CLASS)."""
    model: str | None = None
    """CE checkpoint of the ce policy (None: the bundled one)."""
    per_scenario: int = 1
    obs_mode: str = "state"
    map_size: int = 224
    limit: int | None = None
    seed: int = 0
    workers: int = 1
    keep_failed: bool = False
    overwrite: bool = False
    use_ray: bool = False
    ray_address: str | None = None
    """With `use_ray`: the Ray cluster to join (None: a local instance of `workers` CPUs).
    Its tasks write their episodes into the output folder's journal, so across machines the
    folder must be on a shared file system."""


def identity(split: Split, options: DemoOptions, count: int) -> dict:
    """What makes two runs the same run (a journal or files of other values are not resumed)."""
    from cograsp_ms.policies.pair_policies import BUNDLED_MODEL, MODEL_POLICIES

    model = (options.model or BUNDLED_MODEL) if options.policy in MODEL_POLICIES else None
    ident = {
        "format": "cograsp-ms-demos",
        "split_name": split.name,
        "split_sha256": split.sha256,
        "scenarios": count,
        "policy": options.policy,
        "model_sha256": file_sha256(model) if model else None,
        "per_scenario": options.per_scenario,
        "obs_mode": options.obs_mode,
        "map_size": options.map_size,
        "seed": options.seed,
        "keep_failed": options.keep_failed,
        "planner_config": asdict(FAST),
        "package_version": __version__,
    }
    return json.loads(json.dumps(ident))  # as it reads back (tuples become lists)


def episode_seed(seed: int, scenario: int, k: int) -> int:
    """The reset seed of a scenario's k-th episode (the task draws nothing from it today;
    it is recorded so a replay resets exactly as the recording did)."""
    return int(np.random.SeedSequence((seed, scenario, k)).generate_state(1)[0])


def run_scenario(index: int, entry, options: DemoOptions, journal: Journal) -> list[dict]:
    """Record the scenario's episodes that the journal lacks; the results of all of them."""
    finished = journal.scenario_done(index)
    if finished is not None:
        return [journal.result(index, k) for k in range(finished)]
    from cograsp_ms.candidates import grasp_candidates
    from cograsp_ms.evaluation.protocol import _checked
    from cograsp_ms.evaluation.run import _map
    from cograsp_ms.oracle import FeasibilityOracle
    from cograsp_ms.policies.pair_policies import PairQuery, load_policy

    scenario = entry.load()
    candidates = grasp_candidates(scenario)
    query = PairQuery(scenario, candidates, [options.seed, index], lambda: _map(entry), FeasibilityOracle(scenario, candidates=candidates))
    policy = load_policy(options.policy, options.model)
    results: list[dict] = []
    for n, pair in enumerate(policy.order(query)):
        if len(results) == options.per_scenario or n == MAX_PLANS:
            break
        i, j = _checked(pair, len(candidates), policy.name)
        k, about = len(results), {"pair": [i, j], "scenario": entry.key(), "scenario_index": index}
        recorded = journal.result(index, k)
        if recorded is not None:  # the k-th feasible pair: those before it need no planning
            results += [recorded] if recorded["pair"] == [i, j] else []
            continue
        plan, _ = query.plan(i, j)
        if plan is None:
            continue
        grasps, seed = (candidates[i], candidates[j]), episode_seed(options.seed, index, k)
        record = partial(_recorded, scenario, grasps, plan, seed, options, about)
        results.append(journal.add_episode(index, k, record))
    journal.finish_scenario(index, len(results))
    return results


def _recorded(scenario, grasps, plan, seed: int, options: DemoOptions, about: dict, folder) -> dict:
    """One executed and recorded episode's entry (the journal gives it its folder)."""
    return {**episode.record(scenario, grasps, plan, seed, folder, options.obs_mode, options.map_size), **about}


def collect(split: Split, out: str | Path, options: DemoOptions, progress=None) -> dict:
    """Record (or finish, or find already done) the run; returns the summary."""
    start = time.perf_counter()
    out = Path(out)
    entries = split.scenarios[: options.limit] if options.limit is not None else split.scenarios
    ident = identity(split, options, len(entries))
    journal = Journal(out, ident)
    if (out / f"{KEPT}.json").exists() and not journal.exists() and not options.overwrite:
        return _finished(out, ident, start)
    journal.open(options.overwrite)
    resumed = sum(1 for p in journal.folder.glob("s*-*") if p.is_dir())
    if progress is not None:
        progress.reset(total=len(entries))
    results: dict[int, list[dict]] = {}
    for index, scenario_results in _results(entries, options, journal):
        results[index] = scenario_results
        if progress is not None:
            progress.update(1)
    _assemble(out, split, entries, options, ident, journal, results)
    journal.remove()
    episodes = [r for index in sorted(results) for r in results[index]]

    def mean(key: str) -> float | None:
        return float(np.mean([r[key] for r in episodes])) if episodes else None

    return {
        **_summary(out, episodes, start),
        "resumed_episodes": resumed,
        "seconds_per_demo": mean("seconds"),
        "cpu_seconds_per_demo": mean("cpu_seconds"),
    }


def _results(entries, options: DemoOptions, journal: Journal):
    """(scenario index, results) as scenarios finish: in this process, on `workers` fresh
    (spawned) processes, since a forked copy of a simulator process is not safe, or as Ray
    tasks."""
    if options.use_ray:
        from cograsp_ms import ray_jobs

        tasks = {index: (index, entry, options, journal) for index, entry in enumerate(entries)}
        yield from ray_jobs.results(run_scenario, tasks, options.workers, options.ray_address)
        return
    if options.workers == 1:
        for index, entry in enumerate(entries):
            yield index, run_scenario(index, entry, options, journal)
        return
    pool = worker_pool.start(options.workers)
    pending = {pool.submit(run_scenario, index, entry, options, journal): index for index, entry in enumerate(entries)}
    yield from worker_pool.as_finished(pending, [pool])


def _assemble(out: Path, split: Split, entries, options: DemoOptions, ident: dict, journal: Journal, results) -> None:
    header = {
        "env_info": {
            "env_id": episode.ENV_ID,
            "env_kwargs": episode.env_kwargs(entries[0].load(), options.obs_mode, options.map_size),
            "max_episode_steps": episode.MAX_EPISODE_STEPS,
        },
        "commit_info": None,
        "source_type": "motionplanning",
        "source_desc": episode.SOURCE_DESC,
        "cograsp": {"run": ident, "split_source": split.source, "action_layout": ACTION_LAYOUT, **code_info(), "dependencies": dependency_versions()},
    }
    chosen = {KEPT: [], FAILED: []}
    for index in sorted(results):
        for k, result in enumerate(results[index]):
            about = {key: result[key] for key in ("pair", "scenario", "scenario_index")}
            chosen[KEPT if result["success"] else FAILED].append((journal.episode_folder(index, k), about))
    write_trajectories(out / KEPT, chosen[KEPT], header)
    if options.keep_failed:
        write_trajectories(out / FAILED, chosen[FAILED], header)
    else:
        for suffix in (".json", ".h5"):  # an earlier run's (only --overwrite gets here over finished files)
            (out / FAILED).with_suffix(suffix).unlink(missing_ok=True)


def _summary(out: Path, episodes: list[dict], start: float) -> dict:
    kept = sum(bool(r["success"]) for r in episodes)
    size = (out / f"{KEPT}.h5").stat().st_size
    failed = out / f"{FAILED}.h5"
    return {
        "out": str(out),
        "trajectory": str(out / f"{KEPT}.h5"),
        "failed_trajectory": str(failed) if failed.exists() else None,
        "scenarios_with_episodes": len({r["scenario_index"] for r in episodes}),
        "episodes": len(episodes),
        "demonstrations": kept,
        "failed": len(episodes) - kept,
        "reasons": dict(Counter(r["reason"] for r in episodes)),
        "bytes_per_episode": size / kept if kept else None,
        "seconds": time.perf_counter() - start,
    }


def _finished(out: Path, ident: dict, start: float) -> dict:
    """The summary of a finished run with this identity (from its files)."""
    try:
        files = [json.loads(p.read_text()) for p in (out / f"{KEPT}.json", out / f"{FAILED}.json") if p.exists()]
        theirs = files[0].get("cograsp", {}).get("run")
    except (OSError, ValueError, AttributeError) as err:
        raise SpecError(f"{out / KEPT}.json: not readable as demonstrations ({err}); pass --overwrite to replace it") from None
    if theirs != ident:
        raise SpecError(f"{out}: demonstrations of another run ({settings_difference(theirs, ident)}); pass --overwrite to replace them")
    episodes = [{**e["execution"], **e} for f in files for e in f["episodes"]]
    return {**_summary(out, episodes, start), "resumed_episodes": 0, "seconds_per_demo": None, "cpu_seconds_per_demo": None}
