"""Run HandleLift-v1 with its scripted policy and measure whether the grasp held.

The agent's grasp test measures with it; given a video folder it also films the run, so
the single-robot grasp can be watched exactly as the test measured it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from cograsp_ms.policies.handle_lift_policy import HandleLiftPolicy, LiftSchedule
from cograsp_ms.recording import Filming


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
    with Filming(env, video_dir or None, "handle_lift") as film:
        env = film.env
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
        video = film.save()
    return LiftResult(success, lift, max_slip, grasped, schedule.hold, sim_seconds, video)
