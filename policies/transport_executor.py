"""Full-physics execution of a planned grasp pair in CoGraspTransport-v1.

Both robots: arm to pre-grasp with open grippers, straight approach, close the
force-limited pads, coordinated lift to the 0.45 m carry height, carry with both bases
tracking the TOPP-RA-timed trajectory (absolute base-pose PD targets, i.e. feed-forward
of the timed path plus the drives' feedback) while the arms hold their posture — or,
where the plan swings a base about its handle, follow IK that keeps the gripper where it
is on the object — coordinated lowering at the goal, release, retreat. Nothing but
friction holds the object. Every control step is checked: slip of each handle in its
gripper frame, both pads in contact, reach annulus, arm joint limits, wall/table contact.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np
import torch
from mani_skill.utils.structs.pose import Pose

from cograsp_ms import robot_model
from cograsp_ms.planning.formation import relative_pose
from cograsp_ms.planning.trajectory import TimedTrajectory

SLIP_LIMIT = 0.02
"""Largest allowed drift of a handle in its gripper frame during the carry (m)."""
GOAL_TOLERANCE = 0.25
LOWER_TCP_HEIGHT = 0.25


@dataclass
class ExecutionResult:
    success: bool
    reason: str
    max_slip_m: float
    reach_min_m: float
    reach_max_m: float
    final_pos_err_m: float
    final_yaw_err_rad: float
    sim_seconds: float
    wall_seconds: float

    def to_json(self) -> dict:
        return asdict(self)


class TransportExecutor:
    """Drives the two agents of an env reset at the pair's base poses."""

    pregrasp_offset = 0.10
    reach_s, approach_s, close_s, lift_s, lower_s, release_s = 2.0, 1.5, 1.0, 2.0, 2.0, 1.0

    def __init__(self, env, trajectory: TimedTrajectory, handles: tuple[int, int]):
        self.env, self.task = env, env.unwrapped
        self.agents = self.task.agent.agents
        self.trajectory, self.handles = trajectory, handles
        self.dt = 1.0 / self.task.control_freq
        self.arm_q = [np.asarray(a.keyframes["rest"].qpos[3:9], dtype=float) for a in self.agents]
        self.gripper = [1.0, 1.0]
        self.base_target = [a.base_pose_2d[0].cpu().numpy().astype(float) for a in self.agents]
        self.base_velocity = [np.zeros(3), np.zeros(3)]
        self.steps = 0
        self.max_slip, self.reach_min, self.reach_max = 0.0, np.inf, 0.0
        self.failure: str | None = None
        self.arm_limits = [a.robot.get_qlimits()[0, 3:9].cpu().numpy().T for a in self.agents]

    # ------------------------------------------------------------------ helpers
    def _handle(self, k: int) -> np.ndarray:
        return self.task.handle_positions[0, self.handles[k]].cpu().numpy().astype(float)

    def _ik(self, k: int, point) -> np.ndarray:
        return robot_model.face_and_grasp(self.base_target[k], point, self.arm_q[k])

    def _step(self, check_carry: bool = False):
        action = {
            f"{a.uid}-{k}": torch.tensor(np.concatenate([self.base_target[k], self.base_velocity[k], self.arm_q[k], [self.gripper[k]]]), dtype=torch.float32)[None]
            for k, a in enumerate(self.agents)
        }
        _, _, _, _, info = self.env.step(action)
        self.steps += 1
        if check_carry and self.failure is None:
            self._check(info)
        return info

    def _check(self, info):
        handles = self.task.handle_positions[:, list(self.handles)]  # (1, 2, 3), once per step
        for k, agent in enumerate(self.agents):
            rel = (agent.tcp_pose.inv() * Pose.create_from_pq(handles[:, k])).p[0].cpu().numpy()
            slip = float(np.linalg.norm(rel - self.anchor[k]))
            self.max_slip = max(self.max_slip, slip)
            qpos = agent.robot.get_qpos()[0].cpu().numpy()
            reach = float(np.linalg.norm(qpos[:2] - handles[0, k, :2].cpu().numpy()))
            self.reach_min, self.reach_max = min(self.reach_min, reach), max(self.reach_max, reach)
            q = qpos[3:9]
            lo, hi = self.arm_limits[k]
            if not bool(info[f"grasped_by_{k}"][0]):
                self.failure = "dropped"
            elif slip > SLIP_LIMIT:
                self.failure = "grasp_slip"
            elif not robot_model.REACH_MIN - 0.01 <= reach <= robot_model.REACH_MAX + 0.01:
                self.failure = "reach_violation"
            elif np.any(q < lo - 1e-3) or np.any(q > hi + 1e-3):
                self.failure = "joint_limit"
        if self.failure is None and bool(info["collision"][0]):
            self.failure = "collision"

    def _interpolate_arms(self, goals, seconds, check=False):
        starts = [q.copy() for q in self.arm_q]
        n = max(int(round(seconds / self.dt)), 1)
        for step in range(1, n + 1):
            a = 0.5 - 0.5 * np.cos(np.pi * step / n)
            self.arm_q = [s + (g - s) * a for s, g in zip(starts, goals)]
            self._step(check)

    def _cartesian(self, targets_from, targets_to, seconds, check=False):
        n = max(int(round(seconds / self.dt)), 1)
        for step in range(1, n + 1):
            a = 0.5 - 0.5 * np.cos(np.pi * step / n)
            self.arm_q = [self._ik(k, p0 + (p1 - p0) * a) for k, (p0, p1) in enumerate(zip(targets_from, targets_to))]
            self._step(check)

    def _resampled(self, t, poses) -> np.ndarray:
        """(x, y, yaw) poses of the trajectory, linearly interpolated at times t."""
        return np.stack([np.interp(t, self.trajectory.t, poses[:, d]) for d in range(3)], axis=1)

    def _arm_tracks(self, t, tracks) -> list[np.ndarray | None]:
        """Per carry step, arm joints keeping each TCP fixed in the planned object frame as
        the base swings about its handle; None for a base whose pose relative to the
        object never changes (its arm just holds)."""
        obj = self._resampled(t, self.trajectory.object)
        out = []
        for k, track in enumerate(tracks):
            if np.ptp(relative_pose(obj, track), axis=0).max() < 1e-4:
                out.append(None)
                continue
            on_object = np.linalg.inv(robot_model.base_frame(obj[0])) @ robot_model.tcp_world_pose(track[0], self.arm_q[k])
            q, joints = self.arm_q[k], []
            for frame, base in zip(obj, track):
                result = robot_model.solve_arm_ik(base, robot_model.base_frame(frame) @ on_object, seed=q)
                q = result.q if result.reachable else q  # an unreachable target shows up as slip
                joints.append(q)
            out.append(np.array(joints))
        return out

    # ------------------------------------------------------------------ run
    def run(self) -> ExecutionResult:
        start_wall = time.perf_counter()
        handles = [self._handle(k) for k in range(2)]
        approach = [(h[:2] - b[:2]) / np.linalg.norm(h[:2] - b[:2]) for h, b in zip(handles, self.base_target)]
        pre = [h - self.pregrasp_offset * np.array([d[0], d[1], 0.0]) for h, d in zip(handles, approach)]
        self._interpolate_arms([self._ik(k, pre[k]) for k in range(2)], self.reach_s)
        self._cartesian(pre, handles, self.approach_s)
        self.gripper = [-1.0, -1.0]
        self._interpolate_arms(self.arm_q, self.close_s)
        lifted = [h.copy() for h in handles]
        for p in lifted:
            p[2] = robot_model.CARRY_HEIGHT
        self._cartesian(handles, lifted, self.lift_s)
        handle_poses = [Pose.create_from_pq(self.task.handle_positions[:, h]) for h in self.handles]
        self.anchor = [(a.tcp_pose.inv() * handle_poses[k]).p[0].cpu().numpy() for k, a in enumerate(self.agents)]
        # carry: bases follow the timed trajectory at the control rate, arms hold
        t = np.arange(0.0, self.trajectory.duration + self.dt, self.dt)
        tracks = [self._resampled(t, self.trajectory.robots[:, k]) for k in range(2)]
        for k, track in enumerate(tracks):
            # the base's yaw joint is continuous: follow the plan on the branch the base is on
            track[:, 2] += 2 * np.pi * np.round((self.base_target[k][2] - track[0, 2]) / (2 * np.pi))
        velocities = [np.gradient(track, self.dt, axis=0) for track in tracks]
        arms = self._arm_tracks(t, tracks)
        for n in range(len(t)):
            self.base_target = [tracks[k][n] for k in range(2)]
            self.base_velocity = [velocities[k][n] for k in range(2)]
            self.arm_q = [self.arm_q[k] if arms[k] is None else arms[k][n] for k in range(2)]
            self._step(check_carry=True)
            if self.failure is not None:
                break
        self.base_velocity = [np.zeros(3), np.zeros(3)]
        for _ in range(int(1.0 / self.dt)):  # settle
            self._step(check_carry=self.failure is None)
        if self.failure is None:
            held = [self._handle(k) for k in range(2)]
            low = [h - np.array([0, 0, h[2] - LOWER_TCP_HEIGHT]) for h in held]
            self._cartesian(held, low, self.lower_s)
            self.gripper = [1.0, 1.0]
            self._interpolate_arms(self.arm_q, self.release_s)
            retreat = [self._ik(k, low[k] - self.pregrasp_offset * np.array([*approach_now(self.agents[k]), 0.0])) for k in range(2)]
            self._interpolate_arms(retreat, self.approach_s)
            for _ in range(int(1.0 / self.dt)):
                info = self._step()
        pose = self.task.object.pose
        pos_err = float(np.linalg.norm(pose.p[0, :2].cpu().numpy() - np.asarray(self.task.scenario.goal)))
        final_yaw = float(2 * np.arctan2(pose.q[0, 3].item(), pose.q[0, 0].item()))
        yaw_err = float(abs((final_yaw - self.trajectory.object[-1, 2] + np.pi) % (2 * np.pi) - np.pi))
        reason = self.failure
        if reason is None:
            info = self.task.get_info()
            if not bool(info["object_upright"][0]):
                reason = "dropped"
            elif bool(info["collision"][0]):
                reason = "collision"
            elif pos_err > GOAL_TOLERANCE:
                reason = "goal_missed"
        return ExecutionResult(
            success=reason is None, reason=reason or "ok", max_slip_m=self.max_slip,
            reach_min_m=float(self.reach_min), reach_max_m=float(self.reach_max),
            final_pos_err_m=pos_err, final_yaw_err_rad=yaw_err,
            sim_seconds=self.steps * self.dt, wall_seconds=time.perf_counter() - start_wall,
        )  # fmt: skip


def approach_now(agent) -> np.ndarray:
    """Horizontal approach direction of an agent's gripper."""
    z = agent.tcp_pose.to_transformation_matrix()[0, :3, 2].cpu().numpy()
    return z[:2] / max(np.linalg.norm(z[:2]), 1e-9)
