"""The carry keyframe and the IK helper, checked against the simulated robot."""

import numpy as np
import pytest
from conftest import hold_qpos

from cograsp_ms import robot_model


def tcp_in_base(env):
    agent = env.unwrapped.agent
    tcp = agent.tcp_pose.to_transformation_matrix()[0].numpy()
    base = agent.base_link.pose.to_transformation_matrix()[0].numpy()
    return tcp, base


def test_carry_keyframe_puts_tcp_at_carry_height_and_reach(joint_pos_env):
    hold_qpos(joint_pos_env, joint_pos_env.unwrapped.agent.keyframes["carry"].qpos)
    tcp, base = tcp_in_base(joint_pos_env)
    assert tcp[2, 3] == pytest.approx(0.45, abs=0.01)
    assert np.linalg.norm(tcp[:2, 3] - base[:2, 3]) == pytest.approx(0.55, abs=0.01)
    # gripper horizontal, pointing forward
    assert abs(tcp[2, 2]) < 0.05 and tcp[0, 2] > 0.99


@pytest.mark.parametrize("distance", [0.35, 0.45, 0.55, 0.65, 0.70])
def test_ik_reaches_annulus_at_carry_height(joint_pos_env, distance):
    agent = joint_pos_env.unwrapped.agent
    hold_qpos(joint_pos_env, agent.keyframes["rest"].qpos, steps=1)
    target = robot_model.horizontal_grasp_pose([distance, 0.0, 0.45], approach_yaw=0.0)
    result = agent.solve_ik(target)
    assert result.reachable
    q = np.asarray(agent.keyframes["rest"].qpos, dtype=float).copy()
    q[3:9] = result.q
    hold_qpos(joint_pos_env, q)
    tcp, _ = tcp_in_base(joint_pos_env)
    assert np.linalg.norm(tcp[:3, 3] - target[:3, 3]) < 0.005


def test_ik_reports_far_target_unreachable(joint_pos_env):
    agent = joint_pos_env.unwrapped.agent
    result = agent.solve_ik(robot_model.horizontal_grasp_pose([0.85, 0.0, 0.45], approach_yaw=0.0))
    assert not result.reachable
    assert result.q is None and result.position_error > 0.05


def test_numpy_model_matches_simulator_forward_kinematics(joint_pos_env):
    agent = joint_pos_env.unwrapped.agent
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = np.asarray(agent.keyframes["rest"].qpos, dtype=float).copy()
        q[:3] = rng.uniform([-1, -1, -np.pi], [1, 1, np.pi])
        q[3:9] = rng.uniform(-1.5, 1.5, 6)
        agent.robot.set_qpos(np.asarray(q, dtype=np.float32)[None])
        sim = agent.tcp_pose.to_transformation_matrix()[0].numpy()
        model = robot_model.tcp_world_pose(q[:3], q[3:9])
        assert np.allclose(sim[:3, 3], model[:3, 3], atol=1e-4)
        assert np.allclose(sim[:3, :3], model[:3, :3], atol=1e-3)
