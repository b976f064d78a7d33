"""Run HandleLift-v1 with its scripted policy and measure whether the grasp held.

Used by `cograsp demo` (with a video) and by the agent's grasp test (without one), so the
demo shows exactly what the test measures.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from cograsp_ms.policies.handle_lift_policy import HandleLiftPolicy, LiftSchedule


@dataclass
class LiftResult:
    success: bool
    lift_m: float
    """Rise of the box above its start at the end of the hold."""
    max_slip_m: float
    """Largest drift of the handle in the TCP frame from the end of closing to the end."""
    grasped_throughout: bool
    hold_s: float
    sim_seconds: float
    video: str | None

    def to_json(self) -> dict:
        return asdict(self)


def run_handle_lift(video_dir: str | Path | None = None, schedule: LiftSchedule = LiftSchedule()) -> LiftResult:
    env = gym.make(
        "HandleLift-v1",
        sim_backend="cpu",
        render_backend="cpu",
        render_mode="rgb_array" if video_dir else None,
        control_mode="pd_joint_pos",
        max_episode_steps=100_000,
    )
    staging = None
    if video_dir:
        from mani_skill.utils.wrappers.record import RecordEpisode

        staging = Path(tempfile.mkdtemp(prefix=".lift-", dir=Path(video_dir).parent if Path(video_dir).parent.exists() else None))
        env = RecordEpisode(env, str(staging), save_trajectory=False, save_video=True, video_fps=env.unwrapped.control_freq, save_on_reset=False)
    try:
        env.reset(seed=0)
        task = env.unwrapped
        policy = HandleLiftPolicy(env, schedule)
        start_z = float(task.box.pose.p[0, 2])
        anchor, max_slip, grasped, steps = None, 0.0, True, 0
        while not policy.done:
            _, _, _, _, info = env.step(policy.act())
            steps += 1
            if policy.phase in ("lift", "hold", "done"):
                rel = (task.agent.tcp_pose.inv() * task.handle_pose).p[0].cpu().numpy()
                anchor = rel if anchor is None else anchor
                max_slip = max(max_slip, float(np.linalg.norm(rel - anchor)))
                grasped &= bool(info["is_grasped"][0])
        lift = float(task.box.pose.p[0, 2]) - start_z
        success = bool(info["success"][0]) and grasped
        sim_seconds = steps / task.control_freq
        video = None
        if staging is not None:
            env.flush_video(name="handle_lift")
            out = Path(video_dir)
            out.mkdir(parents=True, exist_ok=True)
            video = str(out / "handle_lift.mp4")
            shutil.move(str(staging / "handle_lift.mp4"), video)
    finally:
        env.close()
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
    return LiftResult(success, lift, max_slip, grasped, schedule.hold, sim_seconds, video)
