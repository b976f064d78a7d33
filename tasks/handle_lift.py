"""Single-robot check of the grasp: lift a test box by its vertical handle."""

from typing import Any

import numpy as np
import sapien
import torch
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.building.ground import build_ground
from mani_skill.utils.structs.pose import Pose

from cograsp_ms import robot_model
from cograsp_ms.registration import register_task
from cograsp_ms.robots import DingoGen3Lite
from cograsp_ms.sim_settings import HANDLE_MATERIAL, grasp_sim_config

UPRIGHT_CYLINDER = [np.sqrt(0.5), 0, np.sqrt(0.5), 0]
"""ManiSkill cylinders lie along x; this turns one upright."""


@register_task("HandleLift-v1")
class HandleLiftEnv(BaseEnv):
    """
    **Task Description:**
    One Dingo-O + Gen3-lite starts 1 m behind a stand carrying a 0.6 kg box with a
    vertical cylindrical handle at its centre. It must drive up, grasp the handle with
    the gripper horizontal at 0.35 m and lift the box 10 cm to the 0.45 m carry height,
    holding it by friction.

    **Randomizations:**
    - none: the check is deterministic.

    **Success Conditions:**
    - the box is at least `lift_height` above its start and both pads grasp the handle.
    """

    SUPPORTED_ROBOTS = ["dingo_gen3lite"]
    agent: DingoGen3Lite

    box_half_size = (0.10, 0.10, 0.02)
    handle_radius = 0.015
    handle_height = 0.10
    box_mass = 0.6
    grasp_height = 0.35
    """Height of the handle's middle above the floor; the lift ends at the 0.45 m carry
    height. (Grasping at 0.45 and lifting to 0.55 would cross the wrist singularity
    J5 = 0, which lies near 0.53 m for a horizontal gripper.)"""
    stand_x = robot_model.GRASP_RADIUS
    """Horizontal distance of the handle from the base centre at the grasp."""
    start_base_x = -1.0
    lift_height = 0.08

    def __init__(self, *args, robot_uids="dingo_gen3lite", **kwargs):
        super().__init__(*args, robot_uids=robot_uids, **kwargs)

    @property
    def _default_sim_config(self):
        return grasp_sim_config()

    @property
    def _default_sensor_configs(self):
        pose = sapien_utils.look_at([1.2, -1.2, 1.2], [0.3, 0.0, 0.4])
        return [CameraConfig("base_camera", pose, 128, 128, np.pi / 2, 0.01, 100)]

    @property
    def _default_human_render_camera_configs(self):
        pose = sapien_utils.look_at([1.0, -1.9, 1.3], [-0.1, 0.0, 0.35])
        return CameraConfig("render_camera", pose, 640, 480, 1.0, 0.01, 100)

    def _load_agent(self, options: dict):
        super()._load_agent(options, sapien.Pose())

    def _load_scene(self, options: dict):
        self.ground = build_ground(self.scene)
        box_top = self.grasp_height - self.handle_height / 2
        stand_h = box_top - 2 * self.box_half_size[2]
        stand = self.scene.create_actor_builder()
        stand_half = [0.15, 0.15, stand_h / 2]
        stand.add_box_collision(half_size=stand_half)
        stand.add_box_visual(half_size=stand_half, material=sapien.render.RenderMaterial(base_color=[0.55, 0.45, 0.35, 1]))
        stand.set_initial_pose(sapien.Pose([self.stand_x, 0, stand_h / 2]))
        self.stand = stand.build_static(name="stand")

        hx, hy, hz = self.box_half_size
        volume = 8 * hx * hy * hz + np.pi * self.handle_radius**2 * self.handle_height
        density = self.box_mass / volume
        material = sapien.physx.PhysxMaterial(**HANDLE_MATERIAL)
        box = self.scene.create_actor_builder()
        box.add_box_collision(half_size=self.box_half_size, material=material, density=density)
        box.add_box_visual(half_size=self.box_half_size, material=sapien.render.RenderMaterial(base_color=[0.2, 0.4, 0.8, 1]))
        handle_pose = sapien.Pose([0, 0, hz + self.handle_height / 2], UPRIGHT_CYLINDER)
        box.add_cylinder_collision(handle_pose, self.handle_radius, self.handle_height / 2, material=material, density=density)
        box.add_cylinder_visual(
            handle_pose, self.handle_radius, self.handle_height / 2, material=sapien.render.RenderMaterial(base_color=[0.95, 0.95, 0.95, 1])
        )
        self._box_start = [self.stand_x, 0, stand_h + hz]
        box.set_initial_pose(sapien.Pose(self._box_start))
        self.box = box.build(name="box")
        self.handle_offset = torch.tensor([0, 0, hz + self.handle_height / 2], device=self.device)

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        with torch.device(self.device):
            b = len(env_idx)
            qpos = torch.tensor(self.agent.keyframes["rest"].qpos, dtype=torch.float32).repeat(b, 1)
            qpos[:, 0] = self.start_base_x
            self.agent.reset(qpos)
            self.box.set_pose(Pose.create_from_pq(torch.tensor(self._box_start).repeat(b, 1)))

    @property
    def handle_pose(self) -> Pose:
        """World pose of the handle's centre."""
        return self.box.pose * Pose.create_from_pq(self.handle_offset)

    def evaluate(self) -> dict[str, Any]:
        lifted = self.box.pose.p[:, 2] - self._box_start[2] >= self.lift_height
        grasped = self.agent.is_grasping(self.box)
        return dict(success=lifted & grasped, is_lifted=lifted, is_grasped=grasped)

    def _get_obs_extra(self, info: dict):
        obs = dict(tcp_pose=self.agent.tcp_pose.raw_pose)
        if "state" in self.obs_mode:
            obs.update(box_pose=self.box.pose.raw_pose, handle_pos=self.handle_pose.p)
        return obs

    def compute_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        reach = 1 - torch.tanh(5 * torch.linalg.norm(self.handle_pose.p - self.agent.tcp_pose.p, axis=1))
        lift = torch.clamp((self.box.pose.p[:, 2] - self._box_start[2]) / self.lift_height, 0, 1)
        return reach + info["is_grasped"] + 2 * lift * info["is_grasped"] + 2 * info["success"]

    def compute_normalized_dense_reward(self, obs: Any, action: torch.Tensor, info: dict):
        return self.compute_dense_reward(obs, action, info) / 6
