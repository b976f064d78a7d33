"""`cograsp evaluate`: every scenario of a split under each policy, in full physics.

`evaluate_scenario` is the pure per-scenario job (any worker runs it): candidates, then
per policy a fresh planner (so no policy plans faster on masks another one built), the
protocol (protocol.py) with the env's map observation rendered on first use, and each
planned pair executed on the CPU backend. `evaluate` streams finished episodes into the
store (episodes.py) in whatever order workers finish them and skips the ones on file.
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path

from cograsp_ms import worker_pool
from cograsp_ms.evaluation.episodes import EpisodeStore
from cograsp_ms.evaluation.protocol import run_episode
from cograsp_ms.policies.pair_policies import MODEL_POLICIES
from cograsp_ms.provenance import code_info, file_sha256, provenance
from cograsp_ms.recording import VIDEO_FPS, VIDEO_SIZE

EPISODES = "episodes.jsonl"


@dataclass(frozen=True)
class EvaluationSettings:
    policies: tuple[str, ...]
    """Policy specs, the evaluated one first, then the baselines."""
    model: str
    """CE checkpoint (used by the policies of MODEL_POLICIES)."""
    ks: tuple[int, ...] = (1, 3, 5)
    seed: int = 0
    max_plans: int = 2000
    """Pairs an `until_success` policy (brute force) may plan before it gives up."""
    videos: str | None = None
    video_episodes: int = 3
    """Film the evaluated policy's attempts in the first N scenarios of the split ..."""
    video_failures: bool = False
    """... or only its failed executions (every execution is filmed, successes deleted)."""
    video_size: tuple[int, int] = VIDEO_SIZE
    video_fps: int = VIDEO_FPS
    radial: bool = False
    """Plan with the radial refinement too (planner.RADIAL), as `--radial` labels."""
    policy_timeout: float | None = 60.0
    """Seconds of its own time a user's MODULE:CLASS policy may take per scenario before it
    is stopped with a `policy_error` (the built-in policies are the package's own code, and
    the oracle's planning inside the policy is what it costs)."""

    def comparable(self, split) -> dict:
        """What must match for episodes to be pooled (the header of the episodes file)."""
        return {
            "split": split.name,
            "split_sha256": split.sha256,
            "policies": list(self.policies),
            "model_sha256": file_sha256(self.model) if set(self.policies) & set(MODEL_POLICIES) else None,
            "ks": list(self.ks),
            "seed": self.seed,
            "max_plans": self.max_plans,
            "policy_timeout": self.policy_timeout,
            **({"radial": True} if self.radial else {}),  # files of runs without it keep their header
        }


_renderer = None


def _map(entry):
    """The map observation of a scenario, from one renderer per process."""
    global _renderer
    from cograsp_ms.dataset.record import MapRenderer

    _renderer = _renderer or MapRenderer()
    return _renderer.render(entry)[0]


def evaluate_scenario(index: int, entry, settings: EvaluationSettings, policies: list[str]) -> list[dict]:
    """The episodes of one split scenario, one per policy spec in `policies`."""
    from cograsp_ms.candidates import grasp_candidates
    from cograsp_ms.cli_args import planner_config
    from cograsp_ms.execution import execute_plan
    from cograsp_ms.oracle import FeasibilityOracle
    from cograsp_ms.policies.pair_policies import PairQuery, load_policy

    scenario = entry.load()
    candidates = grasp_candidates(scenario)
    render_map = lru_cache(maxsize=1)(lambda: _map(entry))
    out = []
    for spec in policies:
        policy = load_policy(spec, settings.model)
        oracle = FeasibilityOracle(scenario, planner_config(settings.radial), candidates)
        query = PairQuery(scenario, candidates, [settings.seed, index], render_map, oracle)
        filming = settings.videos is not None and spec == settings.policies[0] and (settings.video_failures or index < settings.video_episodes)

        def execute(i, j, plan, filming=filming):
            from cograsp_ms.video import VideoSettings

            video = (
                VideoSettings(
                    settings.videos, settings.video_size, settings.video_fps, render_map(), f"{index:04d}_{entry.key().replace('/', '_')}_pair{i}-{j}"
                )
                if filming
                else None
            )
            result, path = execute_plan(scenario, (candidates[i], candidates[j]), plan, video)
            if path is not None and settings.video_failures and result.success:
                os.unlink(path)
                path = None
            return result, path

        attempts = settings.max_plans if getattr(policy, "until_success", False) else max(settings.ks)
        episode = run_episode(query, policy, attempts, execute, settings.policy_timeout if ":" in spec else None)
        scene, obj = Path(entry.scene).stem, Path(entry.object).stem
        out.append(
            {
                "index": index,
                "scenario": entry.key(),
                "scene": scene,
                "object": obj,
                "table": entry.table,
                "yaw_index": entry.yaw_index,
                "spec": spec,
                **episode,
                "git_commit": code_info()["git_commit"],
            }
        )
    return out


def evaluate(
    split,
    out_dir: str | Path,
    settings: EvaluationSettings,
    limit: int | None = None,
    workers: int = 1,
    progress=None,
    use_ray: bool = False,
    ray_address: str | None = None,
) -> dict:
    """Run (or continue) the evaluation into `out_dir/episodes.jsonl`, on `workers`
    processes or on Ray (a local instance of `workers` CPUs, or the cluster at
    `ray_address`); returns the store's episodes of the first `limit` scenarios and the
    seconds this call took."""
    start = time.perf_counter()
    store = EpisodeStore(Path(out_dir) / EPISODES, settings.comparable(split), provenance(evaluation=asdict(settings)))
    entries = list(enumerate(split.scenarios[:limit]))
    names = [policy_name(spec) for spec in settings.policies]
    jobs = {i: [s for s, n in zip(settings.policies, names) if (i, n) not in store.done] for i, _ in entries}
    jobs = {i: specs for i, specs in jobs.items() if specs}
    if progress is not None:
        progress.reset(total=len(entries))
        progress.update(len(entries) - len(jobs))
    tasks = {i: (i, split.scenarios[i], settings, specs) for i, specs in jobs.items()}
    for episodes in run_jobs(evaluate_scenario, tasks, workers, use_ray, ray_address):
        for episode in episodes:
            store.append(episode)
        if progress is not None:
            progress.update(1)
    wanted = {i for i, _ in entries}
    return {"episodes": [e for e in store.episodes if e["index"] in wanted], "seconds": time.perf_counter() - start}


def policy_name(spec: str) -> str:
    from cograsp_ms.policies.pair_policies import load_policy

    return load_policy(spec).name if ":" in spec else spec


def run_jobs(function, tasks: dict, workers: int, use_ray: bool = False, ray_address: str | None = None):
    """`function(*args)` of every task {key: args} as they finish: in this process, on
    `workers` fresh processes, or as Ray tasks (a local instance of `workers` CPUs, or the
    cluster at `ray_address`). The evaluations' one way of spreading scenarios."""
    if use_ray:
        from cograsp_ms import ray_jobs

        for _, result in ray_jobs.results(function, tasks, workers, ray_address):
            yield result
        return
    if workers == 1:
        for args in tasks.values():
            yield function(*args)
        return
    pool = worker_pool.start(workers)
    pending = {pool.submit(function, *args): key for key, args in tasks.items()}
    for _, result in worker_pool.as_finished(pending, [pool]):
        yield result
