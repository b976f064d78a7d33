"""The task's Python API checks what it is given, and the simulated robot is the planner's."""

import json
import re

import gymnasium as gym
import numpy as np
import pytest
import torch
from conftest import closing

from cograsp_ms import robot_model
from cograsp_ms.paths import ASSET_DIR
from cograsp_ms.specs import SpecError


def make(**kw):
    kw.setdefault("sim_backend", "cpu")
    kw.setdefault("render_backend", "none")
    return closing(gym.make("CoGraspTransport-v1", scene="lab", object="lab_bar", **kw))


BAD_POSES = {
    "inside a wall": [[0.05, 2.0, 0.0], [6.5, 2.0, 0.0]],
    "outside the map": [[-1.0, 2.0, 0.0], [6.5, 2.0, 0.0]],
    "NaN": [[float("nan"), 1.0, 0.0], [6.5, 2.0, 0.0]],
    "one pose": [1.0, 1.0, 0.0],
    "wrong shape tensor": torch.zeros(3, 2),
    "not numbers": [["a", "b", "c"], [1, 2, 3]],
    "bases overlap": [[1.0, 1.0, 0.0], [1.2, 1.0, 0.0]],
}


@pytest.mark.parametrize("case", BAD_POSES)
def test_bad_robot_poses_are_rejected_as_kwarg_and_reset_option(case):
    with pytest.raises(ValueError, match=r"^robot_poses"):
        gym.make("CoGraspTransport-v1", scene="lab", object="lab_bar", sim_backend="cpu", render_backend="none", robot_poses=BAD_POSES[case])
    with make() as env:
        with pytest.raises(ValueError, match=r"^robot_poses"):
            env.reset(seed=0, options=dict(robot_poses=BAD_POSES[case]))


def test_good_robot_poses_place_both_bases():
    poses = [[1.0, 1.0, 0.5], [3.0, 1.0, -1.0]]
    with make(robot_poses=torch.tensor(poses)) as env:
        env.reset(seed=0)
        for agent, pose in zip(env.unwrapped.agent.agents, poses):
            np.testing.assert_allclose(agent.base_pose_2d[0].numpy(), pose, atol=1e-5)


THREE = [[0.7, 0.7, 0.0], [2.6, 0.7, 0.0], [0.7, 2.0, 0.0]]
"""Three free base poses in `lab` (the first two its parking poses)."""


def test_three_robots_take_their_poses_actions_and_flags_and_are_filmed(tmp_path):
    """The task with three robots: each base starts at its pose and takes its block of a
    flattened action, each has its TCP pose and grasp flag, RecordEpisode films it; a
    scene with two parking poses needs `robot_poses`, three of them."""
    from mani_skill.utils.wrappers.flatten import FlattenActionSpaceWrapper
    from mani_skill.utils.wrappers.record import RecordEpisode

    uids = ("dingo_gen3lite",) * 3
    with pytest.raises(ValueError, match=r"^robot_poses: .*lab.json lists 2 parking poses for 3 robots"):
        gym.make("CoGraspTransport-v1", scene="lab", object="lab_bar", sim_backend="cpu", render_backend="none", robot_uids=uids)
    with pytest.raises(ValueError, match=r"^robot_poses: expected 3 \[x, y, yaw\] poses"):
        gym.make(
            "CoGraspTransport-v1", scene="lab", object="lab_bar", sim_backend="cpu", render_backend="none", robot_uids=uids, robot_poses=THREE[:2]
        )
    for bad in (("dingo_gen3lite",), None, 3):
        with pytest.raises(ValueError, match=r"^robot_uids"):
            gym.make("CoGraspTransport-v1", scene="lab", object="lab_bar", sim_backend="cpu", render_backend="none", robot_uids=bad)
    spec = json.loads((ASSET_DIR / "scenes" / "lab.json").read_text())
    scene = tmp_path / "lab_for_three.json"
    scene.write_text(json.dumps({**spec, "name": "lab_for_three", "parking": THREE}))
    three = gym.make(
        "CoGraspTransport-v1", scene=str(scene), object="lab_bar", robot_uids=uids, obs_mode="state_dict", render_mode="rgb_array", sim_backend="cpu"
    )
    with closing(three) as env:
        flat = FlattenActionSpaceWrapper(env)
        assert flat.action_space.shape == (3 * 10,)
        recorder = RecordEpisode(flat, str(tmp_path), save_trajectory=False, save_video=True)
        obs, info = recorder.reset(seed=0)
        assert set(obs["agent"]) == {f"dingo_gen3lite-{k}" for k in range(3)} and "tcp_pose_2" in obs["extra"]
        assert {"grasped_by_2", "grasped_by_all"} <= set(info) and "grasped_by_both" not in info
        action = torch.zeros(1, 30)
        action[0, 20] = 0.2  # robot 2's base, forward (x) velocity
        for _ in range(10):
            obs, _, _, _, info = recorder.step(action)
        recorder.flush_video()
        bases = [agent.base_pose_2d[0].numpy() for agent in env.unwrapped.agent.agents]
        with pytest.raises(ValueError, match=r"^robot_poses: .*lab.json lists 2 parking poses for 3 robots"):
            env.reset(options=dict(scenario=dict(scene="lab")))
        assert env.unwrapped.scenario.scene.source == str(scene)  # refused before the scene was rebuilt
    np.testing.assert_allclose(bases[0], THREE[0], atol=0.01)
    np.testing.assert_allclose(bases[1], THREE[1], atol=0.01)
    assert bases[2][0] > THREE[2][0] + 0.02 and abs(bases[2][1] - THREE[2][1]) < 0.01
    assert not info["grasped_by_all"].item()
    videos = list(tmp_path.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_partial_scenario_reset_keeps_the_other_fields():
    with make() as env:
        env.reset(seed=0, options=dict(scenario=dict(scene="train_a", object="long_bar", table=2, yaw=5)))
        before = env.unwrapped.scenario
        env.reset(seed=0, options=dict(scenario=dict(object="rect_panel")))  # reconfigure implied
        after = env.unwrapped.scenario
        assert after.obj.name == "rect_panel" and env.unwrapped.object.name == "object"
        assert (after.scene.name, after.table, after.yaw) == (before.scene.name, before.table, before.yaw)
        with pytest.raises(ValueError, match="scenario: unknown key"):
            env.reset(seed=0, options=dict(scenario=dict(objet="rect_panel")))


@pytest.mark.parametrize(
    "kwargs, says",
    [
        (dict(table="0"), "table: expected an integer, got '0'"),
        (dict(table=1.0), "table: expected an integer, got 1.0"),
        (dict(table=5), "table: index 5 outside the scene's 1 tables"),
        (dict(scene=5), "scene: expected a shipped name or a path to a spec file, got 5"),
        (dict(yaw=2, yaw_rad=0.3), "yaw, yaw_rad: give one of them"),
        (dict(yaw=1.5), "yaw: expected an integer, got 1.5"),
        (dict(yaw=99), "yaw: index 99 outside the scene's 24 orientations"),
        (dict(yaw_rad="x"), "yaw_rad: expected a number of radians, got 'x'"),
        (dict(yaw_rad=float("inf")), "yaw_rad: expected a finite angle"),
        (dict(map_size=0), "map_size: expected a positive integer, got 0"),
    ],
)
def test_bad_kwargs_name_the_keyword_not_a_flag(kwargs, says):
    kwargs = {"scene": "lab", "object": "lab_bar", **kwargs}
    with pytest.raises(ValueError) as caught:
        gym.make("CoGraspTransport-v1", sim_backend="cpu", render_backend="none", **kwargs)
    assert says in str(caught.value) and "--" not in str(caught.value)


def test_reset_refuses_unknown_options_and_both_yaws():
    with make() as env:
        for options, says in (
            (dict(robot_pose=[[1.0, 1.0, 0.0], [3.0, 1.0, 0.0]]), "unknown option 'robot_pose' (did you mean 'robot_poses'?)"),
            (dict(scenario=dict(yaw=1, yaw_rad=0.2)), "yaw, yaw_rad: give one of them"),
            (dict(scenario=dict(tabel=0)), "unknown key 'tabel' (did you mean 'table'?)"),
            (dict(scenario=dict(table="1")), "table: expected an integer, got '1'"),
        ):
            with pytest.raises(ValueError, match=re.escape(says)):
                env.reset(seed=0, options=options)
        env.reset(seed=0, options=dict(scenario=dict(yaw=3)))
        assert env.unwrapped.scenario.yaw == pytest.approx(-np.pi + 3 * np.pi / 12)


def test_bad_spec_reaches_the_user_as_spec_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"polygon": [[0, 0], [1, 0]]}')
    with pytest.raises(SpecError, match="bad.json: polygon"):
        gym.make("CoGraspTransport-v1", object=str(bad), sim_backend="cpu", render_backend="none")
    with make() as env, pytest.raises(SpecError, match="bad.json: polygon"):
        env.reset(seed=0, options=dict(scenario=dict(object=str(bad))))


def test_simulated_chassis_is_the_planners_footprint():
    """The base link's collision box in SAPIEN (built from the URDF) and, rendered from
    above by the map camera, its pixels agree with the planner's footprint polygon."""
    import shapely

    pose = (2.0, 1.2, 0.6)
    with closing(
        gym.make(
            "CoGraspTransport-v1", scene="lab", object="lab_bar", sim_backend="cpu", obs_mode="rgb+segmentation", robot_poses=[pose, (6.0, 2.6, 0.0)]
        )
    ) as env:
        obs, _ = env.reset(seed=0)
        task = env.unwrapped
        base = task.agent.agents[0].base_link
        boxes = [s for s in base._objs[0].collision_shapes if hasattr(s, "half_size")]
        assert len(boxes) == 1
        np.testing.assert_allclose(2 * np.asarray(boxes[0].half_size)[:2], robot_model.FOOTPRINT, atol=1e-6)
        top = boxes[0].local_pose.p[2] + boxes[0].half_size[2] + robot_model.base_link_height()
        assert top == pytest.approx(robot_model.CHASSIS_TOP, abs=1e-6)
        seg = obs["sensor_data"]["map_camera"]["segmentation"][0, ..., 0].cpu().numpy()
        seen = np.isin(seg, [link.per_scene_id[0].item() for link in task.agent.agents[0].robot.links])
        xs, ys = task.scenario.pixel_centres(task.map_size)
        model = shapely.contains_xy(robot_model.footprint_polygon(pose), xs, ys)
    # the tucked arm stays over the chassis: robot 0 seen from above is its footprint
    assert model.sum() > 100
    assert (seen & model).sum() / (seen | model).sum() >= 0.95
