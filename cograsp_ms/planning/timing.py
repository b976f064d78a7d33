"""TOPP-RA time parameterisation of the two bases' paths (toppra: path, constraints and
algorithm as separate objects).

The geometric path is the exact formation path: the object's Bezier curve mapped through
each base's rigid offset, with analytic first and second derivatives, so the timed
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

from cograsp_ms.planning.bezier import BezierPath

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
    """Both bases' (x, y, yaw) along the object path, six degrees of freedom."""

    def __init__(self, path: BezierPath, offsets: np.ndarray):
        self.path, self.offsets = path, np.asarray(offsets, dtype=float)

    @property
    def dof(self) -> int:
        return 3 * len(self.offsets)

    @property
    def path_interval(self):
        return np.array([0.0, float(self.path.segments)])

    def __call__(self, path_positions, order: int = 0):
        s = np.atleast_1d(np.asarray(path_positions, dtype=float))
        q, dq, ddq = self.path(s), self.path.derivative(s), self.path.second_derivative(s)
        c, sn = np.cos(q[:, 2]), np.sin(q[:, 2])
        out = []
        for ox, oy, oyaw in self.offsets:
            rx, ry = c * ox - sn * oy, sn * ox + c * oy  # offset rotated into the world
            if order == 0:
                out.append(np.stack([q[:, 0] + rx, q[:, 1] + ry, q[:, 2] + oyaw], axis=1))
            elif order == 1:
                out.append(np.stack([dq[:, 0] - ry * dq[:, 2], dq[:, 1] + rx * dq[:, 2], dq[:, 2]], axis=1))
            else:
                w, dw = dq[:, 2], ddq[:, 2]
                out.append(np.stack([ddq[:, 0] - ry * dw - rx * w**2, ddq[:, 1] + rx * dw - ry * w**2, dw], axis=1))
        result = np.concatenate(out, axis=1)
        return result[0] if np.ndim(path_positions) == 0 else result


def time_parameterise(path: BezierPath, offsets: np.ndarray, limits: CarryLimits = CarryLimits()):
    """(gridpoints s_i, times t_i) of the time-optimal parameterisation under the limits,
    starting and ending at rest; between gridpoints the path acceleration is constant."""
    geometric = FormationGeometricPath(path, offsets)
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
