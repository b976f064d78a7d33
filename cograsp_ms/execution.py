"""`cograsp execute`: plan a pair, time it, and run it in full physics (optionally filmed)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.planning.trajectory import timed
from cograsp_ms.recording import Filming
from cograsp_ms.policies.transport_executor import ExecutionResult, TransportExecutor
from cograsp_ms.scenario import Scenario


def make_env(scenario: Scenario, robot_poses, render: bool):
    return gym.make(
        "CoGraspTransport-v1", scene=scenario.scene.source, object=scenario.obj.source, table=scenario.table,
        yaw_rad=scenario.yaw, robot_poses=[list(p) for p in robot_poses], control_mode="pd_joint_pos_base_pose",
        obs_mode="state", render_mode="rgb_array" if render else None, sim_backend="cpu",
        render_backend="cpu" if render else "none", max_episode_steps=1_000_000,
    )  # fmt: skip


def execute_pair(scenario: Scenario, i: int, j: int, video_dir: str | Path | None = None, oracle: FeasibilityOracle | None = None,
                 object_feedback: bool = True):  # fmt: skip
    """(ExecutionResult, video path or None); `object_feedback`: the executor's closed loop on the object."""
    oracle = oracle or FeasibilityOracle(scenario)
    plan, reason = oracle.plan(i, j)
    if plan is None:
        return ExecutionResult.infeasible(), None
    trajectory = timed(plan)
    pair = (oracle.candidates[i], oracle.candidates[j])
    env = make_env(scenario, [c.base_pose for c in pair], render=video_dir is not None)
    with Filming(env, video_dir, f"{scenario.scene.name}_{scenario.obj.name}_t{scenario.table}_pair{i}-{j}") as film:
        film.env.reset(seed=0)
        result = TransportExecutor(film.env, trajectory, (pair[0].handle, pair[1].handle), object_feedback).run()
        return result, film.save()
