"""`cograsp execute`: plan a pair (or a team of three), time it, and run it in full physics
(optionally filmed)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.planning.trajectory import timed
from cograsp_ms.policies.transport_executor import ExecutionResult, TransportExecutor
from cograsp_ms.recording import VIDEO_FPS, VIDEO_SIZE, Filming, frame_stride
from cograsp_ms.scenario import Scenario
from cograsp_ms.video import Legible, VideoSettings


def make_env(scenario: Scenario, robot_poses, render: bool, render_size: tuple[int, int] | None = None):
    cameras = {} if render_size is None else dict(human_render_camera_configs=dict(width=render_size[0], height=render_size[1]))
    return gym.make(
        "CoGraspTransport-v1",
        robot_uids=("dingo_gen3lite",) * len(robot_poses),
        scene=scenario.scene.source,
        object=scenario.obj.source,
        table=scenario.table,
        yaw_rad=scenario.yaw,
        robot_poses=[list(p) for p in robot_poses],
        control_mode="pd_joint_pos_base_pose",
        obs_mode="none",  # the executor reads the task's state itself: no observation or reward to compute per step
        reward_mode="none",
        render_mode="rgb_array" if render else None,
        sim_backend="cpu",
        render_backend="cpu" if render else "none",
        max_episode_steps=1_000_000,
        **cameras,
    )


def execute_pair(scenario: Scenario, i: int, j: int, **kwargs):
    """`execute_team` of the ordered pair (i, j)."""
    return execute_team(scenario, (i, j), **kwargs)


def execute_team(
    scenario: Scenario,
    ids: tuple[int, ...],
    video_dir: str | Path | None = None,
    oracle: FeasibilityOracle | None = None,
    object_feedback: bool = True,
    video_size: tuple[int, int] = VIDEO_SIZE,
    video_fps: int = VIDEO_FPS,
):
    """Plan the candidates `ids` (robot k takes ids[k]: a pair, or a team of three) and run
    them: (ExecutionResult, video path or None); `object_feedback`: the executor's closed
    loop on the object."""
    oracle = oracle or FeasibilityOracle(scenario)
    plan, reason = oracle.plan(*ids)
    if plan is None:
        return ExecutionResult.infeasible(reason), None
    video = None if video_dir is None else VideoSettings(str(video_dir), video_size, video_fps)
    return execute_plan(scenario, tuple(oracle.candidates[k] for k in ids), plan, video, object_feedback)


def execute_plan(scenario: Scenario, pair, plan, video: VideoSettings | None = None, object_feedback: bool = True):
    """Time `plan` (robot k at candidate pair[k]) with TOPP-RA and run it in full physics;
    (ExecutionResult, video path or None). The video follows the robots, with the map inset."""
    trajectory = timed(plan)
    kind, ids = ("pair" if len(plan.pair) == 2 else "team"), "-".join(map(str, plan.pair))
    name = (video and video.name) or f"{scenario.scene.name}_{scenario.obj.name}_t{scenario.table}_{kind}{ids}"
    env = make_env(scenario, [c.base_pose for c in pair], render=video is not None, render_size=video and video.size)
    if video is not None:
        title = f"{scenario.scene.name} / {scenario.obj.name} / table {scenario.table} / {kind} {ids}"
        env = Legible(env, trajectory, title, video.map_image, frame_stride(video.fps, env.unwrapped.control_freq))
    with Filming(env, None if video is None else video.folder, name, video and video.fps) as film:
        film.env.reset(seed=0)
        executor = TransportExecutor(film.env, trajectory, tuple(c.handle for c in pair), object_feedback)
        if video is not None:
            env.phase_source = executor
        result = executor.run()
        return result, film.save()
