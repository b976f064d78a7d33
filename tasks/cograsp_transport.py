"""Two (or three) Dingo-O + Gen3-lite robots carry a panel from a table to a room across the corridor."""

from __future__ import annotations

import difflib
import numbers
import os
from typing import Any

import numpy as np
import sapien
import torch
from mani_skill.agents.multi_agent import MultiAgent
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.structs.pose import Pose

from cograsp_ms import robot_model, success
from cograsp_ms.contacts import pairwise_forces
from cograsp_ms.registration import register_task
from cograsp_ms.robots import DingoGen3Lite
from cograsp_ms.scenario import Scenario
from cograsp_ms.sim_settings import grasp_sim_config

from .scenario_builder import ScenarioSceneBuilder

COLLISION_FORCE = 1.0
"""Contact force (N) above which the object or a base touching a wall or a table is a collision."""


@register_task("CoGraspTransport-v1")
class CoGraspTransportEnv(BaseEnv):
    """
    **Task Description:**
    Two (or three: `robot_uids=("dingo_gen3lite",) * 3`) Dingo-O omnidirectional bases with
    Kinova Gen3-lite arms must grasp a flat panel resting on a table by its vertical
    handles, one each, lift it to the 0.45 m carry
    height and carry it through the passages to the centre of the nearest free room on
    the other side of the corridor. Grasps hold by friction only. The scenario (scene,
    object, table, yaw) comes from spec files (docs/FORMATS.md).

    **Randomizations:**
    - none inside a scenario: the object starts on its table at the scenario's yaw; the
      robots start at `robot_poses` (a grasp pair's base poses) or at the scene's first
      parking poses, one a robot. Vary the scenario through the env kwargs or `reset(options=dict(scenario=...,
      reconfigure=True))`.

    **Success Conditions:**
    - the object's centre is within `goal_tolerance` of the goal in the plane, upright,
      and neither it nor a base touches a wall (`collision` fails the episode).
    """

    SUPPORTED_ROBOTS = [("dingo_gen3lite",) * 2, ("dingo_gen3lite",) * 3]
    agent: MultiAgent[tuple[DingoGen3Lite, ...]]

    goal_tolerance = success.GOAL_TOLERANCE
    upright_cos = np.cos(np.deg2rad(success.UPRIGHT_DEG))

    def __init__(
        self,
        *args,
        robot_uids=("dingo_gen3lite", "dingo_gen3lite"),
        scene="lab",
        object="lab_bar",
        table=0,
        yaw=None,
        yaw_rad=None,
        robot_poses=None,
        map_size=224,
        **kwargs,
    ):
        if isinstance(map_size, bool) or not isinstance(map_size, numbers.Integral) or map_size < 1:
            raise ValueError(f"map_size: expected a positive integer, got {map_size!r}")
        self.map_size = int(map_size)
        """Side of the top-down map image in pixels (the CE model's input)."""
        self.scenario = changed_scenario(None, dict(scene=scene, object=object, table=table, yaw=yaw, yaw_rad=yaw_rad))
        uids = tuple(robot_uids) if isinstance(robot_uids, (tuple, list)) else None
        if uids not in [tuple(r) for r in self.SUPPORTED_ROBOTS]:
            raise ValueError(f"robot_uids: expected two or three 'dingo_gen3lite', got {robot_uids!r}")
        self.robot_count = len(uids)
        self.robot_poses = None if robot_poses is None else checked_robot_poses(self.scenario, robot_poses, self.robot_count)
        if self.robot_poses is None:
            self._parking()  # refused here, before a scene is built
        super().__init__(*args, robot_uids=uids, **kwargs)

    # ------------------------------------------------------------------ configuration
    @property
    def _default_sim_config(self):
        return grasp_sim_config()

    @property
    def _default_sensor_configs(self):
        cx, cy, side = self.scenario.map_extent
        pose = sapien_utils.look_at([cx, cy, 20.0], [cx, cy, 0.0], up=[1, 0, 0])
        # perspective parameters are replaced by an orthographic projection in _after_reconfigure
        return [CameraConfig("map_camera", pose, self.map_size, self.map_size, 0.5, 0.1, 40.0)]

    @property
    def _default_human_render_camera_configs(self):
        cx, cy, side = self.scenario.map_extent
        pose = sapien_utils.look_at([cx - 0.05 * side, cy - 0.75 * side, 0.75 * side], [cx, cy, 0.0])
        return CameraConfig("render_camera", pose, 640, 480, 1.0, 0.05, 100)

    def _load_agent(self, options: dict):
        super()._load_agent(options, [sapien.Pose() for _ in range(self.robot_count)])

    def _load_scene(self, options: dict):
        if "scenario" in options:
            self.scenario = options["scenario"]  # resolved by reset
        self.scene_builder = ScenarioSceneBuilder(self, self.scenario)
        self.scene_builder.build()
        self.object = self.scene_builder.object
        self.walls = self.scene_builder.walls
        self.tables = self.scene_builder.tables
        self._hidden_objects.append(self.scene_builder.goal_marker)
        obj = self.scenario.obj
        self._handle_local = torch.tensor(
            [[*h.position, obj.handle_centre_z(k)] for k, h in enumerate(obj.handles)], dtype=torch.float32, device=self.device
        )
        self._goal = torch.tensor(self.scenario.goal, dtype=torch.float32, device=self.device)

    def _after_reconfigure(self, options: dict):
        cx, cy, side = self.scenario.map_extent
        if "map_camera" not in self.scene.sensors:
            return  # render_backend="none": no cameras
        for cam in self.scene.sensors["map_camera"].camera._render_cameras:
            cam.set_orthographic_parameters(0.1, 40.0, side / 2)

    def get_sensor_params(self) -> dict[str, dict[str, torch.Tensor]]:
        """The orthographic map camera has no pinhole intrinsics: its `intrinsic_cv` is the
        affine pixel-from-camera map (pixels per metre on the diagonal, principal point)."""
        params = dict()
        for name, sensor in self._sensors.items():
            if name != "map_camera":
                params[name] = sensor.get_params()
                continue
            side = self.scenario.map_extent[2]
            scale = self.map_size / side
            intrinsic = torch.tensor([[scale, 0, self.map_size / 2], [0, scale, self.map_size / 2], [0, 0, 1]], device=self.device)
            params[name] = dict(
                extrinsic_cv=sensor.camera.get_extrinsic_matrix(),
                cam2world_gl=sensor.camera.get_model_matrix(),
                intrinsic_cv=intrinsic.repeat(self.num_envs, 1, 1),
            )
        return params

    # ------------------------------------------------------------------ episodes
    def reset(self, seed=None, options=None):
        """A new `scenario` in the options rebuilds the scene (it implies reconfigure=True).
        An option this task or ManiSkill does not read is refused, not ignored."""
        unknown = sorted(set(options or {}) - set(RESET_OPTIONS))
        if unknown:
            close = difflib.get_close_matches(unknown[0], RESET_OPTIONS, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (expected {', '.join(RESET_OPTIONS)})"
            raise ValueError(f"reset options: unknown option {unknown[0]!r}{hint}")
        if options and "scenario" in options:
            scenario = changed_scenario(self.scenario, options["scenario"])
            if options.get("robot_poses") is None and self.robot_poses is None:
                self._parking(scenario)  # refused before the scene is rebuilt
            options = {**options, "scenario": scenario, "reconfigure": True}
        return super().reset(seed=seed, options=options)

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        poses = options.get("robot_poses")
        poses = checked_robot_poses(self.scenario, poses, self.robot_count) if poses is not None else self.robot_poses
        poses = self._parking() if poses is None else poses
        with torch.device(self.device):
            b = len(env_idx)
            for agent, pose in zip(self.agent.agents, poses):
                qpos = torch.tensor(agent.keyframes["rest"].qpos, dtype=torch.float32).repeat(b, 1)
                qpos[:, :3] = torch.tensor(pose, dtype=torch.float32)
                agent.reset(qpos)
            x, y, yaw = self.scenario.start_pose
            p = torch.tensor([x, y, self.scenario.rest_height]).repeat(b, 1)
            q = torch.tensor([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)], dtype=torch.float32).repeat(b, 1)
            self.object.set_pose(Pose.create_from_pq(p, q))
            self.object.set_linear_velocity(torch.zeros(b, 3))
            self.object.set_angular_velocity(torch.zeros(b, 3))

    def _parking(self, scenario: Scenario | None = None) -> tuple:
        """The first parking poses of the scenario's scene (this env's by default), one a
        robot; a scene listing fewer than there are robots needs `robot_poses`."""
        scene = (scenario or self.scenario).scene
        parking = scene.parking
        if len(parking) < self.robot_count:
            raise ValueError(
                f"robot_poses: {scene.source} lists {len(parking)} parking poses for {self.robot_count} robots; "
                "give robot_poses (kwarg or reset option) or list more under the scene's parking"
            )
        return parking[: self.robot_count]

    # ------------------------------------------------------------------ state
    @property
    def handle_positions(self) -> torch.Tensor:
        """World positions of the handles' centres, (num_envs, n_handles, 3)."""
        rot = self.object.pose.to_transformation_matrix()[:, :3, :3]
        return self.object.pose.p[:, None, :] + self._handle_local[None] @ rot.transpose(1, 2)

    def evaluate(self) -> dict[str, Any]:
        pose = self.object.pose
        dist = torch.linalg.norm(pose.p[:, :2] - self._goal, axis=1)
        up = pose.to_transformation_matrix()[:, 2, 2]
        agents = self.agent.agents
        pairs = [pair for a in agents for pair in a.pad_pairs(self.object)]
        pairs += [(self.object, self.walls)] + [(a.base_link, other) for a in agents for other in (self.walls, self.tables)]
        forces = pairwise_forces(self.scene, pairs)
        grasped = [a.is_grasping(self.object, pad_forces=forces[2 * k : 2 * k + 2]) for k, a in enumerate(agents)]
        wall_collision = torch.stack([torch.linalg.norm(f, axis=1) > COLLISION_FORCE for f in forces[2 * len(agents) :]]).any(dim=0)
        upright = up >= self.upright_cos
        lifted = pose.p[:, 2] > self.scenario.rest_height + 0.05
        object_at_goal = dist <= self.goal_tolerance
        dropped = (~upright) | ((pose.p[:, 2] < self.scenario.rest_height - 0.05) & ~object_at_goal)
        held = {f"grasped_by_{k}": g for k, g in enumerate(grasped)}
        if len(grasped) == 2:
            held["grasped_by_both"] = grasped[0] & grasped[1]
        return dict(
            success=object_at_goal & upright & ~wall_collision,
            fail=dropped | wall_collision,
            object_at_goal=object_at_goal,
            object_upright=upright,
            object_lifted=lifted,
            **held,
            grasped_by_all=torch.stack(grasped).all(dim=0),
            dropped=dropped,
            collision=wall_collision,
            goal_distance=dist,
        )

    def _get_obs_extra(self, info: dict):
        obs = dict(goal_pos=self._goal.repeat(self.num_envs, 1))
        obs.update({f"tcp_pose_{k}": agent.tcp_pose.raw_pose for k, agent in enumerate(self.agent.agents)})
        if "state" in self.obs_mode:
            obs.update(object_pose=self.object.pose.raw_pose, handle_pos=self.handle_positions.flatten(1))
        return obs

    def compute_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        handles = self.handle_positions
        reward = torch.zeros(self.num_envs, device=self.device)
        for i, agent in enumerate(self.agent.agents):
            reach = torch.linalg.norm(handles - agent.tcp_pose.p[:, None, :], axis=2).min(dim=1).values
            reward += 1 - torch.tanh(5 * reach) + info[f"grasped_by_{i}"].float()
        held = info["grasped_by_all"].float()
        reward += 2 * held * info["object_lifted"].float()
        reward += 4 * held * (1 - torch.tanh(info["goal_distance"] / 2))
        reward[info["success"]] = 15.0
        return reward

    def compute_normalized_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        return self.compute_dense_reward(obs, action, info) / 15.0


SCENARIO_KEYS = ("scene", "object", "table", "yaw", "yaw_rad")
RESET_OPTIONS = ("scenario", "robot_poses", "reconfigure", "env_idx", "reset_to_env_states")
"""Ours, then ManiSkill's own."""


def changed_scenario(current: Scenario | None, change) -> Scenario:
    """The scenario of the env kwargs (current None) or of a `reset(options=dict(scenario=...))`:
    keys scene, object, table, yaw or yaw_rad; those left out (or None) keep their current
    values. Errors name the keyword."""
    if not isinstance(change, dict):
        raise ValueError(f"scenario: expected a dict with keys {', '.join(SCENARIO_KEYS)}, got {type(change).__name__}")
    unknown = sorted(set(change) - set(SCENARIO_KEYS))
    if unknown:
        close = difflib.get_close_matches(unknown[0], SCENARIO_KEYS, n=1)
        hint = f"did you mean {close[0]!r}?" if close else f"expected {', '.join(SCENARIO_KEYS)}"
        raise ValueError(f"scenario: unknown key {unknown[0]!r} ({hint})")
    change = {k: v for k, v in change.items() if v is not None}
    if "yaw" in change and "yaw_rad" in change:
        raise ValueError("yaw, yaw_rad: give one of them (an index into the scene's grid, or radians), not both")
    for key in ("scene", "object"):
        if key in change and not isinstance(change[key], (str, os.PathLike)):
            raise ValueError(f"{key}: expected a shipped name or a path to a spec file, got {change[key]!r}")
    keep = current is not None and "yaw" not in change
    return Scenario.load(
        str(change.get("scene", current.scene.source if current else None)),
        str(change.get("object", current.obj.source if current else None)),
        change.get("table", current.table if current else 0),
        yaw_index=change.get("yaw"),
        yaw_rad=change.get("yaw_rad", current.yaw if keep else None),
    )


def checked_robot_poses(scenario: Scenario, poses, count: int = 2) -> np.ndarray:
    """`count` finite base poses [x, y, yaw] whose footprints lie in the map, clear of walls,
    tables, the object and each other; a ValueError naming `robot_poses` otherwise (a pose
    inside a wall would have physics throw the base out of the map)."""
    try:
        array = np.asarray(poses.cpu() if isinstance(poses, torch.Tensor) else poses, dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is None or array.shape != (count, 3):
        got = f"shape {array.shape}" if array is not None else repr(poses)
        raise ValueError(f"robot_poses: expected {count} [x, y, yaw] poses (shape ({count}, 3)), got {got}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"robot_poses: poses must be finite, got {array.tolist()}")
    for i, pose in enumerate(array):
        if not scenario.base_is_free(pose):
            raise ValueError(f"robot_poses[{i}]: the base at {np.round(pose, 3).tolist()} leaves the map or overlaps a wall, a table or the object")
    overlap = robot_model.overlapping_bases(array)
    if overlap is not None:
        raise ValueError(f"robot_poses: bases {overlap[0]} and {overlap[1]} overlap ({np.round(array, 3).tolist()})")
    return array
