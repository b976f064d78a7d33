"""One demonstration: a planned pair executed in full physics under ManiSkill's
RecordEpisode, written into a folder as `episode.h5` + `episode.json` (RecordEpisode's
own files, one trajectory) beside `result.json` (the executor's verdict).

Everything a replay needs is in the env and reset kwargs, in plain JSON: the env is made
from `env_kwargs` and every episode resets with its scenario and the pair's base poses in
`options` (a scenario in the options rebuilds the scene, so each episode starts from a
freshly built scene, in recording and replay alike, whatever ran before it).
"""

from __future__ import annotations

import time
from pathlib import Path

from cograsp_ms.paths import ASSET_DIR

ENV_ID = "CoGraspTransport-v1"
CONTROL_MODE = "pd_joint_pos_base_pose"
MAX_EPISODE_STEPS = 100_000
"""Far beyond any carry (the task's default, 2000 steps, is 100 s): no recorded step is
marked truncated. `gym.make(env_id, **env_kwargs)` applies it, as ManiSkill's replay does."""
SOURCE_DESC = (
    "CoGrasp-MS: grasp pairs planned by the feasibility oracle (Bezier paths timed with TOPP-RA), executed "
    "in full physics by policies/transport_executor.py; grasps hold by friction only"
)


def spec_reference(kind: str, source: str) -> str:
    """A shipped spec by name (portable across checkouts), any other by its path."""
    path = Path(source).resolve()
    return path.stem if path == (ASSET_DIR / kind / f"{path.stem}.json").resolve() else str(path)


def scenario_kwargs(scenario) -> dict:
    """The task's scenario keywords (env kwargs and `reset(options=dict(scenario=...))`)."""
    return dict(
        scene=spec_reference("scenes", scenario.scene.source),
        object=spec_reference("objects", scenario.obj.source),
        table=int(scenario.table),
        yaw_rad=float(scenario.yaw),
    )


def env_kwargs(scenario, obs_mode: str, map_size: int) -> dict:
    """`gym.make` keywords: CPU physics and a CPU renderer, so a replay can render any
    observation mode from the same kwargs."""
    return dict(
        **scenario_kwargs(scenario),
        map_size=int(map_size),
        control_mode=CONTROL_MODE,
        obs_mode=obs_mode,
        sim_backend="physx_cpu",
        render_backend="cpu",
        max_episode_steps=MAX_EPISODE_STEPS,
    )


def reset_kwargs(scenario, pair, seed: int) -> dict:
    poses = [[float(v) for v in c.base_pose] for c in pair]
    return dict(seed=int(seed), options=dict(scenario=scenario_kwargs(scenario), robot_poses=poses))


def record(scenario, pair, plan, seed: int, folder: Path, obs_mode: str, map_size: int) -> dict:
    """Execute `plan` (robot 0 at candidate pair[0]) recorded into `folder`; the result as
    JSON (the executor's fields) with the wall and CPU seconds of the whole episode (on a
    shared machine they differ)."""
    import gymnasium as gym
    from mani_skill.utils.wrappers.flatten import FlattenActionSpaceWrapper
    from mani_skill.utils.wrappers.record import RecordEpisode

    from cograsp_ms.demos.actions import DictActions
    from cograsp_ms.planning.trajectory import timed
    from cograsp_ms.policies.transport_executor import TransportExecutor

    start, cpu = time.perf_counter(), time.process_time()
    env = gym.make(ENV_ID, **env_kwargs(scenario, obs_mode, map_size))
    recorder = RecordEpisode(
        FlattenActionSpaceWrapper(env),
        str(folder),
        trajectory_name="episode",
        save_video=False,
        save_on_reset=False,
        source_type="motionplanning",
        source_desc=SOURCE_DESC,
    )
    try:
        driven = DictActions(recorder)
        driven.reset(**reset_kwargs(scenario, pair, seed))
        result = TransportExecutor(driven, timed(plan), (pair[0].handle, pair[1].handle)).run()
        recorder.flush_trajectory()
    finally:
        recorder.close()
    return {**result.to_json(), "seconds": time.perf_counter() - start, "cpu_seconds": time.process_time() - cpu}
