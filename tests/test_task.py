"""CoGraspTransport-v1 on the CPU backend: building, resting, observations, recording."""

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
import torch
from conftest import closing

from cograsp_ms import specs
from cograsp_ms.scenario import Scenario, yaw_grid

SCENES = ["train_a", "train_b", "eval", "lab"]
TIGHT_SCENES = ["tight_door", "tight_corner", "l_corridor", "dead_end"]
"""Checked for validity with every object; the rest of this file builds the four above."""
OBJECTS = ["long_bar", "rect_panel", "t_panel", "triangle", "asym_panel", "lab_bar", "l_panel"]


def make(**kw):
    """The task, closed however the test ends."""
    kw.setdefault("sim_backend", "cpu")
    return closing(gym.make("CoGraspTransport-v1", **kw))


def test_every_shipped_scenario_is_valid():
    objects = [specs.load_object(obj) for obj in OBJECTS]  # each spec file read once
    for scene in SCENES + TIGHT_SCENES:
        spec = specs.load_scene(scene)
        for obj in objects:
            for table in range(len(spec.tables)):
                for yaw in yaw_grid(spec.orientations):
                    Scenario(spec, obj, table, float(yaw)).validate()


@pytest.mark.parametrize("scene", SCENES)
def test_every_object_rests_on_every_table(scene):
    """Built on the CPU backend, 40 zero-action steps (2 s) leave the object where it was put,
    and at rest (a creep slower than the 3 mm bound would still show in its speed)."""
    n_tables = len(specs.load_scene(scene).tables)
    with make(scene=scene, object=OBJECTS[0], table=0, render_backend="none") as env:
        for obj in OBJECTS:
            for table in range(n_tables):
                env.reset(seed=0, options=dict(scenario=dict(scene=scene, object=obj, table=table, yaw=3)))
                task = env.unwrapped
                start = task.object.pose.raw_pose.clone()
                for _ in range(40):
                    _, _, _, _, info = env.step(None)
                moved = torch.linalg.norm(task.object.pose.p - start[:, :3]).item()
                speed = torch.linalg.norm(task.object.linear_velocity).item()
                assert moved < 0.003 and speed < 1e-3, (scene, obj, table, moved, speed)
                assert info["object_upright"].item() and not info["fail"].item(), (scene, obj, table)
                # resting on the table top, not sunk into it
                assert task.object.pose.p[0, 2].item() == pytest.approx(task.scenario.rest_height, abs=0.003)


@pytest.mark.parametrize("scene", SCENES)
def test_map_camera_segmentation_matches_planner_raster(scene):
    with make(scene=scene, object="lab_bar", obs_mode="rgb+segmentation") as env:
        obs, _ = env.reset(seed=0)
        task = env.unwrapped
        seg = obs["sensor_data"]["map_camera"]["segmentation"][0, ..., 0].cpu().numpy()
        assert seg.shape == (task.map_size, task.map_size)
        raster = task.scenario.occupancy(task.map_size)
        # pixels the object (lying on its table) hides are judged by neither side
        hidden = (seg == task.object.per_scene_id[0].item()) | raster["object"]
        for name, actor in (("walls", task.walls), ("tables", task.tables)):
            seen = (seg == actor.per_scene_id[0].item()) & ~hidden
            model = raster[name] & ~hidden
            assert model.sum() > 50, (scene, name)
            iou = (seen & model).sum() / (seen | model).sum()
            assert iou >= 0.97, (scene, name, iou)


def test_rgb_obs_returns_map_camera_image():
    with make(obs_mode="rgb") as env:
        obs, _ = env.reset(seed=0)
        rgb = obs["sensor_data"]["map_camera"]["rgb"]
    assert rgb.shape == (1, 224, 224, 3) and rgb.dtype == torch.uint8
    assert rgb.float().std() > 5


def test_state_observation_and_evaluation():
    with make(scene="train_a", object="long_bar", table=2, obs_mode="state_dict") as env:
        obs, info = env.reset(seed=0)
        goal = env.unwrapped.scenario.goal
    extra = obs["extra"]
    assert extra["object_pose"].shape == (1, 7)
    assert extra["handle_pos"].shape == (1, 10 * 3)
    assert extra["goal_pos"].shape == (1, 2)
    assert set(obs["agent"]) == {"dingo_gen3lite-0", "dingo_gen3lite-1"}
    for key in ("success", "fail", "object_at_goal", "grasped_by_both", "collision", "dropped"):
        assert key in info
    assert not info["success"].item() and not info["grasped_by_both"].item()
    np.testing.assert_allclose(extra["goal_pos"][0].numpy(), goal, atol=1e-6)


def test_record_episode_writes_mp4_offscreen(tmp_path):
    from mani_skill.utils.wrappers.record import RecordEpisode

    with make(obs_mode="state", render_mode="rgb_array") as env:
        recorder = RecordEpisode(env, str(tmp_path), save_trajectory=False, save_video=True)
        recorder.reset(seed=0)
        for _ in range(10):
            recorder.step(None)
        recorder.flush_video()
    videos = list(tmp_path.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_maniskill_demo_random_action_runs_the_task():
    cmd = [
        sys.executable,
        "-m",
        "cograsp_ms.launch",
        "mani_skill.examples.demo_random_action",
        "-e",
        "CoGraspTransport-v1",
        "-b",
        "cpu",
        "-rb",
        "cpu",
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    # random actions end the episode: by the time limit, or by driving a base into a wall
    assert "truncated tensor([True])" in run.stdout or "terminated tensor([True])" in run.stdout


def test_user_written_scene_and_object_run_without_code_change(tmp_path):
    hexagon = [[0.4 * np.cos(a), 0.4 * np.sin(a)] for a in np.linspace(0, 2 * np.pi, 7)[:-1]]
    obj = {"polygon": hexagon, "thickness": 0.02, "mass": 0.7, "handles": [{"position": p, "radius": 0.015, "height": 0.1} for p in hexagon]}
    box = lambda x0, y0, x1, y1: [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]  # noqa: E731
    scene = {
        "bounds": [[0, 0], [6, 5]],
        "walls": [
            box(0, 0, 6, 0.1),
            box(0, 4.9, 6, 5),
            box(0, 0.1, 0.1, 4.9),
            box(5.9, 0.1, 6, 4.9),
            box(0.1, 2.45, 2.5, 2.55),
            box(3.5, 2.45, 5.9, 2.55),
        ],
        "rooms": [
            {"id": "west", "polygon": box(0.1, 0.1, 5.9, 2.45), "centre": [3, 1.2], "side": "a"},
            {"id": "east", "polygon": box(0.1, 2.55, 5.9, 4.9), "centre": [3, 3.7], "side": "b"},
        ],
        "tables": [{"centre": [3, 1.0], "size": [0.7, 0.7], "height": 0.25}],
        "parking": [[1.0, 3.5, 0], [5.0, 3.5, 3.14]],
    }
    (tmp_path / "hexagon.json").write_text(json.dumps(obj))
    (tmp_path / "my_room.json").write_text(json.dumps(scene))
    with make(scene=str(tmp_path / "my_room.json"), object=str(tmp_path / "hexagon.json"), obs_mode="rgb") as env:
        obs, info = env.reset(seed=0)
        for _ in range(20):
            obs, _, _, _, info = env.step(None)
        assert env.unwrapped.scenario.goal == (3, 3.7)
    assert info["object_upright"].item() and not info["fail"].item()
    assert obs["sensor_data"]["map_camera"]["rgb"].shape == (1, 224, 224, 3)


def test_show_writes_png_for_spec_paths(tmp_path, capsys):
    import cv2

    from cograsp_ms.cli import main
    from cograsp_ms.paths import ASSET_DIR

    out = tmp_path / "show.png"
    args = ["show", "--scene", str(ASSET_DIR / "scenes" / "lab.json"), "--object", "l_panel", "--yaw", "5", "--out", str(out), "--json"]
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1]) == {"out": str(out)}
    image = cv2.imread(str(out))
    assert image is not None and image.shape[1] > 1000
    assert [p.name for p in tmp_path.iterdir()] == ["show.png"]
