"""TOPP-RA time parameterisation of the two bases' paths (toppra: path, constraints and
algorithm as separate objects).

The geometric path is the exact formation path: the plan's Bezier curve (object pose,
swing angles and radial moves) mapped to each base's pose, with analytic first and second derivatives, so the timed
motion is the verified one. Limits are the Dingo-O's (ROBOT_FACTS, DC control_omni.yaml)
scaled down for carrying: friction grasps and a compliant closed chain want gentle
accelerations (PHYSICS_NOTES carried at <= 0.5 m/s and 0.5 m/s^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint
from toppra.interpolator import AbstractGeometricPath

from cograsp_ms.planning.plan import Plan

ta.setup_logging("WARNING")


@dataclass(frozen=True)
class CarryLimits:
    """Per-axis world-frame base limits while carrying (Dingo-O allows 1.3 m/s, 1.0 m/s^2,
    4 rad/s, 2 rad/s^2)."""

    velocity: float = 0.35
    acceleration: float = 0.35
    yaw_rate: float = 0.6
    yaw_acceleration: float = 0.6


class FormationGeometricPath(AbstractGeometricPath):
    """Every base's (x, y, yaw) along the plan's path, three degrees of freedom a base.

    With object pose (q, theta), handle h and handle-to-base vector d (object frame, at
    zero swing), swing beta and radial move rho: base = q + R(theta) h + l R(phi) d,
    yaw = phi + const, phi = theta + beta, l = 1 + rho / |d|; derivatives follow by the
    chain rule (J = rotation by 90 deg).
    """

    def __init__(self, plan: Plan):
        self.path = plan.path
        self.anchors = np.asarray(plan.grasp_local, dtype=float)
        self.arms = np.asarray(plan.offsets, dtype=float)[:, :2] - self.anchors
        self.yaw_offsets = np.asarray(plan.offsets, dtype=float)[:, 2]
        self.lengths = np.linalg.norm(self.arms, axis=1)

    @property
    def dof(self) -> int:
        return 3 * len(self.anchors)

    @property
    def path_interval(self):
        return np.array([0.0, float(self.path.segments)])

    def __call__(self, path_positions, order: int = 0):
        s = np.atleast_1d(np.asarray(path_positions, dtype=float))
        q, dq, ddq = self.path(s), self.path.derivative(s), self.path.second_derivative(s)
        out, robots = [], len(self.anchors)
        for k, (h, d) in enumerate(zip(self.anchors, self.arms)):
            h_w, d_w = _rotated(h, q[:, 2]), _rotated(d, q[:, 2] + q[:, 3 + k])  # handle and arm in the world
            w, dw = dq[:, 2], ddq[:, 2]  # object yaw rate and its derivative
            p, dp = dq[:, 2] + dq[:, 3 + k], ddq[:, 2] + ddq[:, 3 + k]  # base yaw rate and its derivative
            r = 3 + robots + k  # the arm's length factor l and its derivatives
            ell, dl, ddl = (1.0 + q[:, r] / self.lengths[k])[:, None], (dq[:, r] / self.lengths[k])[:, None], (ddq[:, r] / self.lengths[k])[:, None]
            if order == 0:
                xy, yaw = q[:, :2] + h_w + ell * d_w, q[:, 2] + q[:, 3 + k] + self.yaw_offsets[k]
            elif order == 1:
                xy, yaw = dq[:, :2] + _perp(h_w) * w[:, None] + ell * _perp(d_w) * p[:, None] + dl * d_w, p
            else:
                arm, turning = ell * d_w, ell * _perp(d_w)
                xy = ddq[:, :2] + _perp(h_w) * dw[:, None] - h_w * (w**2)[:, None] + turning * dp[:, None] - arm * (p**2)[:, None]
                xy = xy + 2 * dl * _perp(d_w) * p[:, None] + ddl * d_w
                yaw = dp
            out.append(np.concatenate([xy, yaw[:, None]], axis=1))
        result = np.concatenate(out, axis=1)
        return result[0] if np.ndim(path_positions) == 0 else result


def _rotated(v, angle) -> np.ndarray:
    """(N, 2): vector v rotated by each angle."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[0] - s * v[1], s * v[0] + c * v[1]], axis=1)


def _perp(v) -> np.ndarray:
    """J v: each row rotated by +90 degrees."""
    return np.stack([-v[:, 1], v[:, 0]], axis=1)


def time_parameterise(plan: Plan, limits: CarryLimits = CarryLimits()):
    """(gridpoints s_i, times t_i) of the time-optimal parameterisation under the limits,
    starting and ending at rest; between gridpoints the path acceleration is constant."""
    geometric = FormationGeometricPath(plan)
    path, offsets = plan.path, plan.offsets
    per_base_v = [limits.velocity, limits.velocity, limits.yaw_rate]
    per_base_a = [limits.acceleration, limits.acceleration, limits.yaw_acceleration]
    vlim = np.array(per_base_v * len(offsets))
    alim = np.array(per_base_a * len(offsets))
    constraints = [
        constraint.JointVelocityConstraint(np.stack([-vlim, vlim], axis=1)),
        constraint.JointAccelerationConstraint(np.stack([-alim, alim], axis=1)),
    ]
    gridpoints = np.linspace(0.0, float(path.segments), max(100, 25 * path.segments) + 1)
    instance = algo.TOPPRA(constraints, geometric, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel")
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    if sd is None:
        raise RuntimeError("TOPP-RA found no parameterisation")
    sd = np.maximum(sd, 0.0)  # path velocities ds/dt at the gridpoints
    ds = np.diff(gridpoints)
    dt = 2 * ds / np.maximum(sd[:-1] + sd[1:], 1e-9)
    return gridpoints, np.concatenate([[0.0], np.cumsum(dt)]), sd


def sample_times(gridpoints: np.ndarray, times: np.ndarray, speeds: np.ndarray, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Times at `rate` Hz over the motion and the path parameter s at each."""
    t = np.arange(0.0, times[-1], 1.0 / rate)
    t = np.append(t, times[-1])
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    tau = t - times[k]
    accel = (speeds[k + 1] ** 2 - speeds[k] ** 2) / (2 * np.maximum(gridpoints[k + 1] - gridpoints[k], 1e-12))
    s = gridpoints[k] + speeds[k] * tau + 0.5 * accel * tau**2
    return t, np.clip(np.minimum(s, gridpoints[k + 1]), 0, gridpoints[-1])
