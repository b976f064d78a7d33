"""Holonomic base controllers in simulation."""

import numpy as np
import pytest
import torch
from conftest import closing, make_empty


def test_base_velocity_moves_one_metre_along_x():
    with closing(make_empty(control_mode="pd_joint_delta_pos")) as env:
        env.reset(seed=0)
        agent = env.unwrapped.agent
        control_dt = 1.0 / env.unwrapped.control_freq
        speed = 0.5
        steps = int(round(1.0 / speed / control_dt))
        action = torch.zeros(1, env.action_space.shape[-1])
        action[0, 0] = speed / 1.3  # normalised body-frame vx
        start = agent.base_pose_2d[0].numpy().copy()
        for _ in range(steps):
            env.step(action)
        action[0, 0] = 0
        for _ in range(20):
            env.step(action)
        end = agent.base_pose_2d[0].numpy()
    assert end[0] - start[0] == pytest.approx(1.0, abs=0.02)
    assert abs(end[1] - start[1]) < 0.02
    assert abs(np.rad2deg(end[2] - start[2])) < 1.0


def test_base_pose_mode_reaches_world_pose():
    with closing(make_empty(control_mode="pd_joint_pos_base_pose")) as env:
        env.reset(seed=0)
        agent = env.unwrapped.agent
        rest = agent.keyframes["rest"].qpos
        goal = np.array([0.8, -0.5, 0.6])
        action = torch.tensor(np.concatenate([goal, np.zeros(3), rest[3:9], [1.0]]), dtype=torch.float32)[None]
        for _ in range(80):
            env.step(action)
        end = agent.base_pose_2d[0].numpy()
    assert np.allclose(end, goal, atol=0.01)
