"""Full-physics execution of a planned grasp pair (or team of three) in CoGraspTransport-v1.

Every robot: arm to pre-grasp with open grippers, straight approach, close the
force-limited pads, coordinated lift to the 0.45 m carry height, carry with the bases
tracking the TOPP-RA-timed trajectory (absolute base-pose PD targets, i.e. feed-forward
of the timed path plus the drives' feedback, corrected from the measured object pose by
`ObjectFeedback` unless switched off) while the arms hold their posture — or, where the
plan swings a base about its handle or moves it along the line to it, follow IK that keeps
the gripper where it is on the object — coordinated lowering at the goal, release,
retreat. Nothing but
friction holds the object. Every carry step is checked: slip of each handle in its
gripper frame, both pads of every gripper in contact, reach annulus, arm joint limits, wall/table contact.
Success is the task's own `evaluate()` verdict at the end with no per-step check failed.
The object's and the bases' errors against the plan are recorded at every step of the
lift, carry and lowering.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields

import numpy as np
import torch
from mani_skill.utils.structs.pose import Pose

from cograsp_ms import robot_model, success
from cograsp_ms.planning.formation import relative_pose
from cograsp_ms.planning.trajectory import TimedTrajectory
from cograsp_ms.reasons import Reason

LOWER_TCP_HEIGHT = 0.25
PHASES = ("lift", "carry", "swing", "lower")
"""Tracked phases; "swing" is the part of the carry where a base's planned pose relative
to the object changes (it swings about its handle or moves along the line to it)."""
SWING_RATE = 1e-3
"""A carry step is a swing where some base's planned pose in the object frame changes
faster than this (m/s, rad/s); Bezier segments of constant swing do not change it at all."""
FEEDBACK_GAIN = 0.3
"""Share of the object's pose error taken off the formation's correction per control step."""
CORRECTION_LIMIT = (0.03, 0.03)
"""Largest correction of the formation (m, rad): the bases never leave their plan by more."""
QUANTITIES = (("object_pos", "m"), ("object_yaw", "rad"), ("base_pos", "m"), ("base_yaw", "rad"))
"""Tracked errors and their units, as named in the result's fields."""
NAN = float("nan")


@dataclass(frozen=True)
class Tracking:
    """Errors against the plan, one row per tracked control step: planar distance (m) and
    absolute yaw difference (rad) of the object and of each base."""

    phase: np.ndarray  # (N,) names from PHASES
    object_pos: np.ndarray  # (N,)
    object_yaw: np.ndarray  # (N,)
    base_pos: np.ndarray  # (N, R)
    base_yaw: np.ndarray  # (N, R)

    @classmethod
    def from_rows(cls, phases: list[str], errors: list, robots: int = 2) -> Tracking:
        """Per step: a phase and (object pos, object yaw, each base's pos, each base's yaw)."""
        e = np.asarray(errors, dtype=float).reshape(len(phases), 2 + 2 * robots)
        return cls(np.asarray(phases, dtype=str), e[:, 0], e[:, 1], e[:, 2 : 2 + robots], e[:, 2 + robots :])

    @classmethod
    def concatenate(cls, parts: list[Tracking]) -> Tracking:
        return cls(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)))

    def select(self, rows: np.ndarray) -> Tracking:
        return Tracking(*(getattr(self, f.name)[rows] for f in fields(self)))

    def distribution(self, stats=("max", "p99")) -> dict[str, float]:
        """{"object_pos_err_max_m": ..., "object_pos_err_p99_m": ..., ...} over all steps and
        all bases; a stat is "max" or "p<percentile>"; NaN where no step was tracked."""
        out = {}
        for name, unit in QUANTITIES:
            values = getattr(self, name).ravel()
            for stat in stats:
                q = 100.0 if stat == "max" else float(stat[1:])
                out[f"{name}_err_{stat}_{unit}"] = float(np.percentile(values, q)) if values.size else NAN
        return out

    def by_phase(self) -> dict[str, dict]:
        """Steps, maxima and p99 of each phase that occurred."""
        return {p: {"steps": int(n), **self.select(self.phase == p).distribution()} for p in PHASES if (n := np.sum(self.phase == p))}


@dataclass
class ObjectFeedback:
    """Closes the loop on the object while carrying (it is what must clear the walls): the
    formation's targets are moved by one rigid correction, a turn about the planned object
    centre and a shift, that accumulates `gain` times the object's measured pose error each
    step and is clipped to `limit`. The bases move together, so the closed chain through
    the friction grasps is neither stretched nor twisted and the reach is the planned one."""

    gain: float = FEEDBACK_GAIN
    limit: tuple[float, float] = CORRECTION_LIMIT
    correction: np.ndarray = field(default_factory=lambda: np.zeros(3))  # (dx, dy, dyaw)

    def update(self, object_error: np.ndarray) -> None:
        c = self.correction - self.gain * np.asarray(object_error, dtype=float)
        c[:2] *= min(1.0, self.limit[0] / max(float(np.hypot(c[0], c[1])), 1e-12))
        c[2] = np.clip(c[2], -self.limit[1], self.limit[1])
        self.correction = c

    def apply(self, planned_object: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """`pose` (x, y, yaw) moved with the formation by the current correction."""
        dx, dy, turn = self.correction
        c, s = np.cos(turn), np.sin(turn)
        rx, ry = pose[0] - planned_object[0], pose[1] - planned_object[1]
        return np.array([planned_object[0] + c * rx - s * ry + dx, planned_object[1] + s * rx + c * ry + dy, pose[2] + turn])


@dataclass
class ExecutionResult:
    """`success` = the task's evaluate() success at the end and no per-step check failed;
    `reason` names the first thing that went wrong (the per-step failure, else why the task
    did not succeed). Measured values are NaN when nothing was executed."""

    success: bool
    reason: Reason
    task_success: bool
    task_fail: bool
    step_failure: Reason | None
    """First per-step check that failed: grasp_slip, dropped, reach_violation, joint_limit, collision."""
    plan_reason: Reason | None = None
    """Why the planner found no plan (e.g. same_handle), when `reason` is plan_infeasible."""
    max_slip_m: float = NAN
    reach_min_m: float = NAN
    reach_max_m: float = NAN
    final_pos_err_m: float = NAN
    final_yaw_err_rad: float = NAN
    object_pos_err_max_m: float = NAN
    object_pos_err_p99_m: float = NAN
    object_yaw_err_max_rad: float = NAN
    object_yaw_err_p99_rad: float = NAN
    base_pos_err_max_m: float = NAN
    base_pos_err_p99_m: float = NAN
    base_yaw_err_max_rad: float = NAN
    base_yaw_err_p99_rad: float = NAN
    tracking_by_phase: dict = field(default_factory=dict)
    sim_seconds: float = 0.0
    wall_seconds: float = 0.0
    tracking: Tracking | None = field(default=None, repr=False, compare=False)
    """Per-step errors (the executor's `tracking`); not part of the JSON."""

    @classmethod
    def infeasible(cls, plan_reason: Reason) -> ExecutionResult:
        return cls(success=False, reason=Reason.PLAN_INFEASIBLE, task_success=False, task_fail=False, step_failure=None, plan_reason=plan_reason)

    def to_json(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "tracking"}
        out["reason"] = self.reason.value
        out["step_failure"] = None if self.step_failure is None else self.step_failure.value
        out["plan_reason"] = None if self.plan_reason is None else self.plan_reason.value
        return out


class TransportExecutor:
    """Drives the agents of an env with two or three robots reset at the candidates' base
    poses; `handles[k]` is robot k's handle."""

    pregrasp_offset = 0.10
    reach_s, approach_s, close_s, lift_s, lower_s, release_s = 2.0, 1.5, 1.0, 2.0, 2.0, 1.0

    def __init__(self, env, trajectory: TimedTrajectory, handles: tuple[int, ...], object_feedback: bool = True):
        self.env, self.task = env, env.unwrapped
        self.agents = self.task.agent.agents
        self.robots = range(len(self.agents))
        if not len(handles) == trajectory.robots.shape[1] == len(self.agents):
            raise ValueError(
                f"TransportExecutor: {len(handles)} handles and a trajectory of {trajectory.robots.shape[1]} robots for an env of {len(self.agents)}"
            )
        self.trajectory, self.handles = trajectory, handles
        self.dt = 1.0 / self.task.control_freq
        self.arm_q = [np.asarray(a.keyframes["rest"].qpos[3:9], dtype=float) for a in self.agents]
        self.gripper = [1.0 for _ in self.robots]
        self.base_target = [self._base_pose(k) for k in self.robots]
        self.base_velocity = [np.zeros(3) for _ in self.robots]
        self.steps = 0
        self.phase = "approach"
        """What the robots are doing now (a video's caption): approach, grasp, then PHASES
        (lift, carry, swing, lower), settle between carry and lower, release."""
        self.max_slip, self.reach_min, self.reach_max = 0.0, np.inf, 0.0
        self.failure: Reason | None = None
        self.arm_limits = [a.robot.get_qlimits()[0, 3:9].cpu().numpy().T for a in self.agents]
        self.reference: tuple[str, np.ndarray, list[np.ndarray]] | None = None
        """(phase, planned object pose, planned base poses) the step being taken is measured against."""
        self.feedback = ObjectFeedback(gain=FEEDBACK_GAIN if object_feedback else 0.0)
        self.object_error = np.zeros(3)
        """Measured minus planned object pose after the last tracked step (dx, dy, dyaw)."""
        self._phases: list[str] = []
        self._errors: list[list[float]] = []
        self.tracking = Tracking.from_rows([], [], len(self.agents))

    # ------------------------------------------------------------------ helpers
    def _handle(self, k: int) -> np.ndarray:
        return self.task.handle_positions[0, self.handles[k]].cpu().numpy().astype(float)

    def _base_pose(self, k: int) -> np.ndarray:
        return self.agents[k].base_pose_2d[0].cpu().numpy().astype(float)

    def _object_pose(self) -> np.ndarray:
        """Planar (x, y, yaw) of the object (yaw about the vertical of an upright object)."""
        pose = self.task.object.pose
        return np.array([*pose.p[0, :2].tolist(), 2 * np.arctan2(pose.q[0, 3].item(), pose.q[0, 0].item())])

    def _ik(self, k: int, point) -> np.ndarray:
        return robot_model.face_and_grasp(self.base_target[k], point, self.arm_q[k])

    def _step(self, check_carry: bool = False):
        action = {
            f"{a.uid}-{k}": torch.tensor(
                np.concatenate([self.base_target[k], self.base_velocity[k], self.arm_q[k], [self.gripper[k]]]), dtype=torch.float32
            )[None]
            for k, a in enumerate(self.agents)
        }
        _, _, _, _, info = self.env.step(action)
        self.steps += 1
        if check_carry and self.failure is None:
            self._check(info)
        if self.reference is not None:
            self._track(*self.reference)

    def _track(self, phase: str, planned_object, planned_bases):
        self.object_error = pose_delta(self._object_pose(), planned_object)
        pos, yaw = zip(*(planar_error(pose_delta(self._base_pose(k), planned_bases[k])) for k in self.robots))
        self._phases.append(phase)
        self._errors.append([*planar_error(self.object_error), *pos, *yaw])

    def _check(self, info):
        """Record the step's first failed check (robot 0's before robot 1's, then contact)."""
        handles = self.task.handle_positions[:, list(self.handles)]  # (1, R, 3), once per step
        failures = [self._check_robot(k, handles[:, k], info) for k in self.robots]
        failures.append(Reason.COLLISION if bool(info["collision"][0]) else None)
        self.failure = next((f for f in failures if f is not None), None)

    def _check_robot(self, k: int, handle, info) -> Reason | None:
        agent = self.agents[k]
        rel = (agent.tcp_pose.inv() * Pose.create_from_pq(handle)).p[0].cpu().numpy()
        slip = float(np.linalg.norm(rel - self.anchor[k]))
        self.max_slip = max(self.max_slip, slip)
        qpos = agent.robot.get_qpos()[0].cpu().numpy()
        reach = float(np.linalg.norm(qpos[:2] - handle[0, :2].cpu().numpy()))
        self.reach_min, self.reach_max = min(self.reach_min, reach), max(self.reach_max, reach)
        lo, hi = self.arm_limits[k]
        if not bool(info[f"grasped_by_{k}"][0]):
            return Reason.DROPPED
        if slip > success.SLIP_LIMIT:
            return Reason.GRASP_SLIP
        if not robot_model.REACH_MIN - success.REACH_TOLERANCE <= reach <= robot_model.REACH_MAX + success.REACH_TOLERANCE:
            return Reason.REACH_VIOLATION
        if np.any(qpos[3:9] < lo - 1e-3) or np.any(qpos[3:9] > hi + 1e-3):
            return Reason.JOINT_LIMIT
        return None

    def _ramp(self, seconds):
        """Fractions 0 < a <= 1 of a smooth (cosine) move, one per control step."""
        n = max(int(round(seconds / self.dt)), 1)
        return 0.5 - 0.5 * np.cos(np.pi * np.arange(1, n + 1) / n)

    def _interpolate_arms(self, goals, seconds):
        starts = [q.copy() for q in self.arm_q]
        for a in self._ramp(seconds):
            self.arm_q = [s + (g - s) * a for s, g in zip(starts, goals)]
            self._step()

    def _cartesian(self, targets_from, targets_to, seconds):
        for a in self._ramp(seconds):
            self.arm_q = [self._ik(k, p0 + (p1 - p0) * a) for k, (p0, p1) in enumerate(zip(targets_from, targets_to))]
            self._step()

    def _lower(self, seconds) -> list[np.ndarray]:
        """Every TCP straight down to LOWER_TCP_HEIGHT keeping their orientation (after a
        swing a gripper is not square to its base: squaring it would twist the grasp on
        the handle); returns where the TCPs end."""
        starts = [robot_model.tcp_world_pose(self.base_target[k], self.arm_q[k]) for k in self.robots]
        for a in self._ramp(seconds):
            for k, start in enumerate(starts):
                target = start.copy()
                target[2, 3] += (LOWER_TCP_HEIGHT - start[2, 3]) * a
                result = robot_model.solve_arm_ik(self.base_target[k], target, seed=self.arm_q[k])
                self.arm_q[k] = result.q if result.reachable else self.arm_q[k]
            self._step()
        return [np.array([*start[:2, 3], LOWER_TCP_HEIGHT]) for start in starts]

    def _resampled(self, t, poses) -> np.ndarray:
        """(x, y, yaw) poses of the trajectory, linearly interpolated at times t."""
        return np.stack([np.interp(t, self.trajectory.t, poses[:, d]) for d in range(3)], axis=1)

    def _planned(self, t) -> tuple[np.ndarray, list[np.ndarray]]:
        """Object poses and each base's poses of the plan at times t."""
        tracks = [self._resampled(t, self.trajectory.robots[:, k]) for k in self.robots]
        for k, track in enumerate(tracks):
            # the base's yaw joint is continuous: follow the plan on the branch the base is on
            track[:, 2] += 2 * np.pi * np.round((self.base_target[k][2] - track[0, 2]) / (2 * np.pi))
        return self._resampled(t, self.trajectory.object), tracks

    def _arm_tracks(self, obj, tracks) -> list[np.ndarray | None]:
        """Per carry step, the arm's joint targets keeping each TCP fixed in the planned
        object frame as the base flexes (swings about its handle, moves along the line to
        it); None for a base whose pose relative to the object never changes (its arm just
        holds). A target leads the IK solution by damping / stiffness times its velocity: a
        joint-position PD drive holds a moving joint that far behind its target, and the
        gripper would drag its handle by as much."""
        out = []
        for k, track in enumerate(tracks):
            if np.ptp(relative_pose(obj, track), axis=0).max() < 1e-4:
                out.append(None)
                continue
            start = np.linalg.inv(robot_model.base_frame(self.trajectory.object[0]))
            on_object = start @ robot_model.tcp_world_pose(self.trajectory.robots[0, k], self.arm_q[k])
            q, joints = self.arm_q[k], []
            for frame, base in zip(obj, track):
                result = robot_model.solve_arm_ik(base, robot_model.base_frame(frame) @ on_object, seed=q)
                q = result.q if result.reachable else q  # an unreachable target shows up as slip
                joints.append(q)
            joints = np.array(joints)
            lag = self.agents[k].arm_damping / self.agents[k].arm_stiffness
            out.append(joints + lag * np.gradient(joints, self.dt, axis=0))
        return out

    def _phase_labels(self, obj, tracks) -> np.ndarray:
        """ "swing" for carry steps at which some base moves relative to the planned object."""
        rates = [np.abs(np.gradient(relative_pose(obj, track), self.dt, axis=0)).max(axis=1) for track in tracks]
        return np.where(np.max(rates, axis=0) > SWING_RATE, "swing", "carry")

    # ------------------------------------------------------------------ run
    def run(self) -> ExecutionResult:
        start_wall = time.perf_counter()
        self._grasp_and_lift()
        self._carry()
        self.base_velocity = [np.zeros(3) for _ in self.robots]
        self.phase = "settle"
        for _ in range(int(1.0 / self.dt)):
            self._step(check_carry=self.failure is None)
        if self.failure is None:
            self._put_down()
        return self._result(time.perf_counter() - start_wall)

    def _grasp_and_lift(self):
        handles = [self._handle(k) for k in self.robots]
        approach = [(h[:2] - b[:2]) / np.linalg.norm(h[:2] - b[:2]) for h, b in zip(handles, self.base_target)]
        pre = [h - self.pregrasp_offset * np.array([d[0], d[1], 0.0]) for h, d in zip(handles, approach)]
        self._interpolate_arms([self._ik(k, pre[k]) for k in self.robots], self.reach_s)
        self._cartesian(pre, handles, self.approach_s)
        self.gripper = [-1.0 for _ in self.robots]
        self.phase = "grasp"
        self._interpolate_arms(self.arm_q, self.close_s)
        lifted = [h.copy() for h in handles]
        for p in lifted:
            p[2] = robot_model.CARRY_HEIGHT
        self.reference = ("lift", self.trajectory.object[0], list(self.trajectory.robots[0]))
        self.phase = "lift"
        self._cartesian(handles, lifted, self.lift_s)
        handle_poses = [Pose.create_from_pq(self.task.handle_positions[:, h]) for h in self.handles]
        self.anchor = [(a.tcp_pose.inv() * handle_poses[k]).p[0].cpu().numpy() for k, a in enumerate(self.agents)]

    def _carry(self):
        """Bases follow the timed trajectory at the control rate, arms hold (or follow a
        swing). A step is measured against the plan at its end; it commands the plan at its
        middle, since the drives hold that target (with the plan's velocity) over the step."""
        t = np.arange(self.dt, self.trajectory.duration + self.dt, self.dt)
        obj, tracks = self._planned(t)
        command_obj, commands = self._planned(t - self.dt / 2)
        velocities = [np.gradient(track, self.dt, axis=0) for track in commands]
        arms = self._arm_tracks(command_obj, commands)
        phases = self._phase_labels(obj, tracks)
        for n in range(len(t)):
            self.feedback.update(self.object_error)
            self.base_target = [self.feedback.apply(command_obj[n], commands[k][n]) for k in self.robots]
            self.base_velocity = [velocities[k][n] for k in self.robots]
            self.arm_q = [self.arm_q[k] if arms[k] is None else arms[k][n] for k in self.robots]
            self.reference = (str(phases[n]), obj[n], [tracks[k][n] for k in self.robots])
            self.phase = self.reference[0]
            self._step(check_carry=True)
            if self.failure is not None:
                return

    def _put_down(self):
        end_object, end_bases = self._planned(np.array([self.trajectory.duration]))
        self.reference = ("lower", end_object[0], [track[0] for track in end_bases])
        self.phase = "lower"
        low = self._lower(self.lower_s)
        self.reference = None
        self.phase = "release"
        self.gripper = [1.0 for _ in self.robots]
        self._interpolate_arms(self.arm_q, self.release_s)
        retreat = [self._ik(k, low[k] - self.pregrasp_offset * np.array([*approach_now(self.agents[k]), 0.0])) for k in self.robots]
        self._interpolate_arms(retreat, self.approach_s)
        for _ in range(int(1.0 / self.dt)):
            self._step()

    def _result(self, wall_seconds: float) -> ExecutionResult:
        """The task's verdict at the end beside the executor's per-step checks."""
        self.tracking = Tracking.from_rows(self._phases, self._errors, len(self.agents))
        verdict = self.task.evaluate()
        task_success, task_fail = bool(verdict["success"][0]), bool(verdict["fail"][0])
        pos_err = float(np.linalg.norm(self._object_pose()[:2] - np.asarray(self.task.scenario.goal)))
        reason = self.failure or (Reason.OK if task_success else task_failure(verdict))
        return ExecutionResult(
            success=task_success and self.failure is None,
            reason=reason,
            task_success=task_success,
            task_fail=task_fail,
            step_failure=self.failure,
            max_slip_m=self.max_slip,
            reach_min_m=float(self.reach_min),
            reach_max_m=float(self.reach_max),
            final_pos_err_m=pos_err,
            final_yaw_err_rad=planar_error(pose_delta(self._object_pose(), self.trajectory.object[-1]))[1],
            **self.tracking.distribution(),
            tracking_by_phase=self.tracking.by_phase(),
            sim_seconds=self.steps * self.dt,
            wall_seconds=wall_seconds,
            tracking=self.tracking,
        )


def task_failure(verdict: dict) -> Reason:
    """Why the task's evaluate() did not count the transport a success."""
    if bool(verdict["collision"][0]):
        return Reason.COLLISION
    if bool(verdict["dropped"][0]):
        return Reason.DROPPED
    return Reason.GOAL_MISSED


def pose_delta(pose, planned) -> np.ndarray:
    """(dx, dy, dyaw) of a pose from the planned one, the yaw difference wrapped to [-pi, pi)."""
    d = np.asarray(pose, dtype=float) - np.asarray(planned, dtype=float)
    d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
    return d


def planar_error(delta) -> tuple[float, float]:
    """Planar distance and absolute yaw difference of a pose delta."""
    return float(np.hypot(delta[0], delta[1])), float(abs(delta[2]))


def approach_now(agent) -> np.ndarray:
    """Horizontal approach direction of an agent's gripper."""
    z = agent.tcp_pose.to_transformation_matrix()[0, :3, 2].cpu().numpy()
    return z[:2] / max(np.linalg.norm(z[:2]), 1e-9)
