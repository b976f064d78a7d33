"""Clearpath Dingo-O holonomic base carrying a Kinova Gen3-lite arm and 2-finger gripper."""

import numpy as np
import sapien
import torch
from mani_skill.agents.base_agent import BaseAgent, Keyframe
from mani_skill.agents.controllers import (
    PDBaseVelControllerConfig,
    PDEEPoseControllerConfig,
    PDJointPosControllerConfig,
    PDJointPosMimicControllerConfig,
    PDJointPosVelControllerConfig,
    deepcopy_dict,
)
from mani_skill.agents.registration import register_agent
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import common
from mani_skill.utils.structs import Pose
from mani_skill.utils.structs.actor import Actor

from cograsp_ms import robot_model
from cograsp_ms.arm_kinematics import IKResult
from cograsp_ms.contacts import pairwise_forces
from cograsp_ms.paths import ROBOT_URDF

PAD_MATERIAL = dict(static_friction=1.0, dynamic_friction=1.0, restitution=0.0)
"""Rubber-like finger pads; PHYSICS_NOTES: mu ~ 1 on pads and handles holds robustly."""


@register_agent()
class DingoGen3Lite(BaseAgent):
    """Dingo-O base driven through planar virtual joints (x, y, yaw), Gen3-lite arm on the
    centre channel, prismatic-pad gripper closing horizontally when the approach is."""

    uid = "dingo_gen3lite"
    urdf_path = str(ROBOT_URDF)
    urdf_config = dict(
        _materials=dict(pad=PAD_MATERIAL),
        link=dict(
            left_finger_link=dict(material="pad", patch_radius=0.02, min_patch_radius=0.01),
            right_finger_link=dict(material="pad", patch_radius=0.02, min_patch_radius=0.01),
        ),
    )

    keyframes = dict(
        rest=Keyframe(
            pose=sapien.Pose(),
            # arm tucked over the chassis, gripper open
            qpos=np.array([0, 0, 0, *np.deg2rad([0, 20, 140, 90, -60, 0]), robot_model.GRIPPER_OPEN_TRAVEL, robot_model.GRIPPER_OPEN_TRAVEL]),
        ),
        carry=Keyframe(
            pose=sapien.Pose(),
            # TCP 0.55 m ahead of the base centre at 0.45 m, approach forward, fingers
            # closing horizontally (IK of robot_model.solve_horizontal_grasp), gripper open
            qpos=np.array(
                [0, 0, 0, -0.14261, -0.39309, 1.69936, 1.29025, -0.53906, -1.32838, robot_model.GRIPPER_OPEN_TRAVEL, robot_model.GRIPPER_OPEN_TRAVEL]
            ),
        ),
    )

    base_joint_names = list(robot_model.BASE_JOINTS)
    arm_joint_names = list(robot_model.ARM_JOINTS)
    gripper_joint_names = list(robot_model.GRIPPER_JOINTS)
    ee_link_name = "tcp"

    arm_stiffness = 1e3
    arm_damping = 1e2
    arm_force_limit = [10, 14, 10, 7, 7, 7]
    """Gen3-lite URDF efforts (K2), N*m."""
    gripper_grip_force = 20.0
    """Squeeze per finger on a 30 mm handle (N): PHYSICS_NOTES' robust choice."""
    gripper_open = robot_model.GRIPPER_OPEN_TRAVEL
    """Pad travel per side when open: 105 mm opening."""

    @property
    def _sensor_configs(self):
        return [
            CameraConfig(
                uid="wrist_camera",
                pose=sapien.Pose(),
                width=128,
                height=128,
                fov=np.pi / 2,
                near=0.01,
                far=10,
                mount=self.robot.links_map["wrist_camera_link"],
            )
        ]

    @property
    def _controller_configs(self):
        # -------------------------------------------------------------------------- #
        # Arm
        # -------------------------------------------------------------------------- #
        arm_pd_joint_pos = PDJointPosControllerConfig(
            self.arm_joint_names,
            None,
            None,
            self.arm_stiffness,
            self.arm_damping,
            self.arm_force_limit,
            normalize_action=False,
        )
        arm_pd_joint_delta_pos = PDJointPosControllerConfig(
            self.arm_joint_names,
            -0.1,
            0.1,
            self.arm_stiffness,
            self.arm_damping,
            self.arm_force_limit,
            use_delta=True,
        )
        arm_pd_ee_delta_pose = PDEEPoseControllerConfig(
            joint_names=self.arm_joint_names,
            pos_lower=-0.1,
            pos_upper=0.1,
            rot_lower=-0.1,
            rot_upper=0.1,
            stiffness=self.arm_stiffness,
            damping=self.arm_damping,
            force_limit=self.arm_force_limit,
            ee_link=self.ee_link_name,
            urdf_path=robot_model.arm_only_urdf(),
            root_link_name="arm_base_link",
        )
        # -------------------------------------------------------------------------- #
        # Gripper
        # -------------------------------------------------------------------------- #
        # NOTE (cograsp): a spring-like PD, not a pure force drive: closed target 0, so a
        # 30 mm handle (15 mm per pad) is squeezed with gripper_grip_force per finger,
        # and the pads keep sideways stiffness (PHYSICS_NOTES, "finger drive").
        grip_stiffness = self.gripper_grip_force / 0.015
        gripper_pd_joint_pos = PDJointPosMimicControllerConfig(
            self.gripper_joint_names,
            0.0,
            self.gripper_open,
            grip_stiffness,
            20.0,
            3 * self.gripper_grip_force,
            mimic={"right_finger_joint": {"joint": "left_finger_joint"}},
        )
        # -------------------------------------------------------------------------- #
        # Base
        # -------------------------------------------------------------------------- #
        # Dingo-O limits (DC control_omni.yaml): |vx|, |vy| <= 1.3 m/s, |wz| <= 4 rad/s.
        base_limit = [robot_model.BASE_MAX_SPEED, robot_model.BASE_MAX_SPEED, robot_model.BASE_MAX_YAW_RATE]
        base_pd_vel = PDBaseVelControllerConfig(
            self.base_joint_names,
            lower=[-v for v in base_limit],
            upper=base_limit,
            damping=1000,
            force_limit=500,
        )
        # Absolute world-frame base pose (x, y, yaw) plus its velocity as feed-forward, for
        # trajectory tracking: without the velocity target the damping makes a moving base
        # lag by damping / stiffness * speed, and two bases lagging differently stretch the
        # closed chain through the object.
        base_pd_pose = PDJointPosVelControllerConfig(
            self.base_joint_names,
            None,
            None,
            stiffness=2e4,
            damping=3e3,
            force_limit=2e3,
            normalize_action=False,
            vel_lower=[-v for v in base_limit],
            vel_upper=base_limit,
        )

        controller_configs = dict(
            pd_joint_delta_pos=dict(base=base_pd_vel, arm=arm_pd_joint_delta_pos, gripper=gripper_pd_joint_pos),
            pd_joint_pos=dict(base=base_pd_vel, arm=arm_pd_joint_pos, gripper=gripper_pd_joint_pos),
            pd_ee_delta_pose=dict(base=base_pd_vel, arm=arm_pd_ee_delta_pose, gripper=gripper_pd_joint_pos),
            pd_joint_pos_base_pose=dict(base=base_pd_pose, arm=arm_pd_joint_pos, gripper=gripper_pd_joint_pos),
        )
        # Make a deepcopy in case users modify any config
        return deepcopy_dict(controller_configs)

    def _after_init(self):
        self.base_link = self.robot.links_map["base_link"]
        self.tcp = self.robot.links_map["tcp"]
        self.finger1_link = self.robot.links_map["left_finger_link"]
        self.finger2_link = self.robot.links_map["right_finger_link"]
        self.arm_joint_indices = [self.robot.active_joints_map[n].active_index[0].item() for n in self.arm_joint_names]

    @property
    def tcp_pose(self) -> Pose:
        return self.tcp.pose

    @property
    def tcp_pos(self) -> torch.Tensor:
        return self.tcp.pose.p

    @property
    def base_pose_2d(self) -> torch.Tensor:
        """(x, y, yaw) of the base in the robot's root frame, shape (num_envs, 3)."""
        return self.robot.get_qpos()[:, :3]

    def is_grasping(self, object: Actor, min_force=0.5, max_angle=85, pad_forces=None):
        """Both pads press on `object` with a force pointing into the pad (batched bool);
        `pad_forces`: the (left, right) pads' contact forces with it, if already read."""
        l_contact_forces, r_contact_forces = pad_forces or pairwise_forces(self.scene, self.pad_pairs(object))
        lforce = torch.linalg.norm(l_contact_forces, axis=1)
        rforce = torch.linalg.norm(r_contact_forces, axis=1)
        # the left pad opens along its +y, the right pad along its -y
        ldirection = self.finger1_link.pose.to_transformation_matrix()[..., :3, 1]
        rdirection = -self.finger2_link.pose.to_transformation_matrix()[..., :3, 1]
        langle = common.compute_angle_between(ldirection, l_contact_forces)
        rangle = common.compute_angle_between(rdirection, r_contact_forces)
        lflag = torch.logical_and(lforce >= min_force, torch.rad2deg(langle) <= max_angle)
        rflag = torch.logical_and(rforce >= min_force, torch.rad2deg(rangle) <= max_angle)
        return torch.logical_and(lflag, rflag)

    def pad_pairs(self, object: Actor) -> list:
        """(left pad, object), (right pad, object): the contacts `is_grasping` reads."""
        return [(self.finger1_link, object), (self.finger2_link, object)]

    def is_static(self, threshold: float = 0.2, base_threshold: float = 0.05):
        qvel = self.robot.get_qvel()
        return torch.all(qvel[..., 3:-2].abs() <= threshold, dim=1) & torch.all(qvel[..., :3].abs() <= base_threshold, dim=1)

    def solve_ik(self, tcp_target: sapien.Pose | np.ndarray, env_idx: int = 0) -> IKResult:
        """Arm joints that put the TCP at `tcp_target` (world frame) from the current base
        pose of sub-scene `env_idx`; `IKResult.reachable` is False when no solution exists."""
        target = tcp_target.to_transformation_matrix() if isinstance(tcp_target, sapien.Pose) else tcp_target
        root = self.robot.pose.raw_pose[env_idx].cpu().numpy()
        root_pose = sapien.Pose(root[:3], root[3:]).to_transformation_matrix()
        target_in_root = np.linalg.inv(root_pose) @ np.asarray(target, dtype=float)
        qpos = self.robot.get_qpos()[env_idx].cpu().numpy()
        return robot_model.solve_arm_ik(qpos[:3], target_in_root, seed=qpos[self.arm_joint_indices])
