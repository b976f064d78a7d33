"""Scripted drive-grasp-lift for HandleLift-v1 (control mode `pd_joint_pos`).

It drives the base with velocity feedback onto the grasp position, moves the arm
through IK waypoints (pre-grasp, straight approach, lift) and closes the force-limited
gripper: a plain, readable reference for how the agent is commanded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from cograsp_ms import robot_model


@dataclass(frozen=True)
class LiftSchedule:
    """Durations of the phases, seconds."""

    drive_max: float = 6.0
    reach: float = 2.0
    approach: float = 1.5
    close: float = 1.0
    lift: float = 2.0
    hold: float = 5.0


class HandleLiftPolicy:
    """Stateful policy: call `act(env)` once per control step of one HandleLift-v1 env."""

    pregrasp_offset = 0.10
    """Pre-grasp TCP stands this far before the handle along the approach."""
    lift_height = 0.10
    sag_gain = 0.2
    """Per-step integral gain of the TCP height correction while lifting and holding."""

    def __init__(self, env, schedule: LiftSchedule = LiftSchedule()):
        self.env = env.unwrapped
        self.agent = self.env.agent
        self.schedule = schedule
        self.dt = 1.0 / self.env.control_freq
        self.phase = "drive"
        self.phase_t = 0.0
        self.arm_q = np.asarray(self.agent.keyframes["rest"].qpos[3:9], dtype=float)
        self.start_q = self.arm_q.copy()
        self.handle = self.env.handle_pose.p[0].cpu().numpy().astype(float)
        self.grasp_base = np.array([self.handle[0] - self.env.stand_x, self.handle[1], 0.0])
        self.gripper = 1.0
        self.sag = 0.0

    def _ik(self, point) -> np.ndarray:
        return robot_model.face_and_grasp(self.agent.robot.get_qpos()[0, :3].cpu().numpy(), point, self.arm_q)

    def _base_velocity(self) -> np.ndarray:
        """Body-frame (vx, vy, wz) driving the base onto the grasp pose, normalised."""
        x, y, yaw = self.agent.robot.get_qpos()[0, :3].cpu().numpy()
        err = self.grasp_base - np.array([x, y, yaw])
        c, s = np.cos(yaw), np.sin(yaw)
        body = np.array([c * err[0] + s * err[1], -s * err[0] + c * err[1], err[2]])
        cmd = np.clip(2.0 * body, [-0.5, -0.5, -1.0], [0.5, 0.5, 1.0])
        limits = [robot_model.BASE_MAX_SPEED, robot_model.BASE_MAX_SPEED, robot_model.BASE_MAX_YAW_RATE]
        return cmd / np.array(limits), float(np.linalg.norm(err[:2]))

    def _next_phase(self, name: str):
        self.phase, self.phase_t = name, 0.0
        self.start_q = self.arm_q.copy()

    def act(self, _obs=None) -> torch.Tensor:
        s = self.schedule
        # the base holds the grasp pose by feedback in every phase (a zero velocity
        # target alone lets arm reaction forces push it away)
        base_cmd, dist = self._base_velocity()
        pre = self.handle - np.array([self.pregrasp_offset, 0, 0])
        if self.phase == "drive":
            if dist < 0.003 or self.phase_t >= s.drive_max:
                self._next_phase("reach")
                self.goal_q = self._ik(pre)
        elif self.phase == "reach":
            frac = min(self.phase_t / s.reach, 1.0)
            self.arm_q = self.start_q + (self.goal_q - self.start_q) * (0.5 - 0.5 * np.cos(np.pi * frac))
            if frac >= 1.0:
                self._next_phase("approach")
        elif self.phase == "approach":
            frac = min(self.phase_t / s.approach, 1.0)
            self.arm_q = self._ik(pre + (self.handle - pre) * frac)
            if frac >= 1.0:
                self._next_phase("close")
        elif self.phase == "close":
            self.gripper = -1.0
            if self.phase_t >= s.close:
                self._next_phase("lift")
        elif self.phase in ("lift", "hold"):
            frac = min(self.phase_t / s.lift, 1.0) if self.phase == "lift" else 1.0
            goal = self.handle + np.array([0, 0, self.lift_height * (0.5 - 0.5 * np.cos(np.pi * frac))])
            # integral action on the TCP height: the compliant arm sags under the payload
            tcp_z = float(self.agent.tcp_pose.p[0, 2])
            self.sag = float(np.clip(self.sag + self.sag_gain * (goal[2] - tcp_z), -0.02, 0.02))
            self.arm_q = self._ik(goal + np.array([0, 0, self.sag]))
            if self.phase == "lift" and frac >= 1.0:
                self._next_phase("hold")
            elif self.phase == "hold" and self.phase_t >= s.hold:
                self.phase = "done"
        self.phase_t += self.dt
        action = np.concatenate([base_cmd, self.arm_q, [self.gripper]])
        return torch.tensor(action, dtype=torch.float32)[None]

    @property
    def done(self) -> bool:
        return self.phase == "done"
