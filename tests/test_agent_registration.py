"""The agent as an outside user meets it: gym.make on Empty-v1, every control mode, a render."""

import subprocess
import sys

import cv2
import numpy as np
import pytest
import torch
from conftest import closing, make_empty


def test_empty_env_loads_steps_and_renders(tmp_path):
    with closing(make_empty(render_mode="rgb_array")) as env:
        env.reset(seed=0)
        for _ in range(5):
            env.step(env.action_space.sample())
        frame = env.render()[0].cpu().numpy()
        agent = env.unwrapped.agent
        assert "carry" in agent.keyframes and "rest" in agent.keyframes
        assert agent.base_link.name == "base_link" and agent.tcp.name == "tcp"
    assert frame.ndim == 3 and frame.std() > 1


@pytest.mark.parametrize("mode", ["pd_joint_delta_pos", "pd_joint_pos", "pd_ee_delta_pose", "pd_joint_pos_base_pose"])
def test_every_control_mode_steps(mode):
    with closing(make_empty(control_mode=mode)) as env:
        env.reset(seed=0)
        for _ in range(3):
            env.step(torch.zeros(env.action_space.shape))


def test_ee_delta_pose_moves_tcp_up():
    with closing(make_empty(control_mode="pd_ee_delta_pose")) as env:
        env.reset(seed=0)
        agent = env.unwrapped.agent
        agent.robot.set_qpos(torch.tensor(agent.keyframes["carry"].qpos, dtype=torch.float32)[None])
        env.unwrapped.agent.controller.reset()
        start = agent.tcp_pose.p[0].numpy().copy()
        action = torch.zeros(env.action_space.shape)
        action[..., 5] = 0.5  # arm group follows the 3 base dims: +z of the EE delta
        for _ in range(10):
            env.step(action)
        end = agent.tcp_pose.p[0].numpy()
    assert end[2] - start[2] > 0.02


def test_offscreen_render_contains_robot(tmp_path):
    """A camera's segmentation shows the robot's links where the RGB image is not background."""
    with closing(make_empty(obs_mode="rgb+segmentation", render_mode="rgb_array")) as env:
        obs, _ = env.reset(seed=0)
        rgb = obs["sensor_data"]["base_camera"]["rgb"][0].numpy()
        seg = obs["sensor_data"]["base_camera"]["segmentation"][0, ..., 0].numpy()
        robot_ids = [link.per_scene_id[0].item() for link in env.unwrapped.agent.robot.links]
    out = tmp_path / "robot.png"
    assert cv2.imwrite(str(out), rgb[..., ::-1])
    robot_mask = np.isin(seg, robot_ids)
    assert robot_mask.mean() > 0.01  # about 2 % of the 128 x 128 view
    saved = cv2.imread(str(out))[..., ::-1]
    assert saved.shape == rgb.shape
    # robot pixels look different from the rest of the picture
    assert np.abs(saved[robot_mask].mean(0) - saved[~robot_mask].mean(0)).max() > 10


def test_no_generic_top_level_modules_installed(tmp_path):
    code = "import importlib.util as u; print([m for m in ('tasks','robots','policies','assets') if u.find_spec(m)])"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_maniskill_demo_script_runs_our_task():
    cmd = [sys.executable, "-m", "cograsp_ms.launch", "mani_skill.examples.demo_random_action", "-e", "HandleLift-v1", "-b", "cpu", "-rb", "cpu"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "truncated tensor([True])" in out.stdout


def test_base_turns_past_two_pi_without_wrapping():
    """A carry may turn a base by more than 2 pi from zero: its yaw joint must follow a pose
    target past 2 pi (PhysX wraps a continuous joint there, and the base spun a full turn)."""
    with closing(make_empty(control_mode="pd_joint_pos_base_pose")) as env:
        env.reset(seed=0)
        agent = env.unwrapped.agent
        arm = agent.robot.get_qpos()[0, 3:9].numpy()
        readings = []
        for k in range(450):
            target = 2.0 + 0.01 * k  # rad, passing 2 pi at step 229
            env.step(torch.tensor(np.concatenate([[0.0, 0.0, target], [0.0, 0.0, 0.5], arm, [0.0]]), dtype=torch.float32)[None])
            readings.append((target, float(agent.robot.get_qpos()[0, 2])))
    after_start = np.array(readings[100:])
    assert np.abs(after_start[:, 1] - after_start[:, 0]).max() < 0.1
