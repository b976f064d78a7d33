"""Piecewise cubic Bezier curves in the object's configuration space (x, y, yaw).

Each segment has four control points; consecutive segments meet with equal control-point
differences (C1), and the first and last differences are zero (zero velocity at both
ends), as in the paper's constraints (Appendix B).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

_BERNSTEIN_D = np.array([[-3, 3, 0, 0], [0, -3, 3, 0], [0, 0, -3, 3]], dtype=float)


@dataclass(frozen=True)
class BezierPath:
    control: np.ndarray  # (segments, 4, dim)

    @property
    def segments(self) -> int:
        return self.control.shape[0]

    def __call__(self, s: np.ndarray) -> np.ndarray:
        """Points at path parameters s in [0, segments] (segment k covers [k, k + 1])."""
        s = np.asarray(s, dtype=float)
        flat = np.ascontiguousarray(s.reshape(-1))
        out = np.empty((len(flat), self.control.shape[2]))
        _points(np.ascontiguousarray(self.control, dtype=float), flat, out)
        return out.reshape(*s.shape, self.control.shape[2])

    def derivative(self, s: np.ndarray) -> np.ndarray:
        """d/ds at path parameters s."""
        s = np.clip(np.asarray(s, dtype=float), 0, self.segments)
        k = np.minimum(s.astype(int), self.segments - 1)
        u = (s - k)[..., None]
        c = self.control[k]
        d0, d1, d2 = (c[..., 1, :] - c[..., 0, :]), (c[..., 2, :] - c[..., 1, :]), (c[..., 3, :] - c[..., 2, :])
        return 3 * ((1 - u) ** 2 * d0 + 2 * (1 - u) * u * d1 + u**2 * d2)

    def second_derivative(self, s: np.ndarray) -> np.ndarray:
        s = np.clip(np.asarray(s, dtype=float), 0, self.segments)
        k = np.minimum(s.astype(int), self.segments - 1)
        u = (s - k)[..., None]
        c = self.control[k]
        return 6 * ((1 - u) * (c[..., 2, :] - 2 * c[..., 1, :] + c[..., 0, :]) + u * (c[..., 3, :] - 2 * c[..., 2, :] + c[..., 1, :]))


@numba.njit(cache=True)
def _points(control, s, out):
    """Bernstein form, one sample at a time (the dense check evaluates thousands per plan)."""
    segments = control.shape[0]
    for n in range(s.shape[0]):
        x = min(max(s[n], 0.0), float(segments))
        k = min(int(x), segments - 1)
        u = x - k
        a = 1.0 - u
        b0, b1, b2, b3 = a**3.0, 3.0 * (a * a) * u, 3.0 * a * (u * u), u**3.0
        for d in range(control.shape[2]):
            out[n, d] = b0 * control[k, 0, d] + b1 * control[k, 1, d] + b2 * control[k, 2, d] + b3 * control[k, 3, d]


@numba.njit(cache=True)
def _pull_back(w, tangent, reach, inner, boxes_lo, boxes_hi):
    """Halve each inner waypoint's reach (up to 12 times, else drop it) until both its
    control points sit inside their segments' boxes; in place."""
    for i in inner:
        for _ in range(12):
            inside = True
            for d in range(w.shape[1]):
                before = w[i, d] - reach[i] * tangent[i, d]
                after = w[i, d] + reach[i] * tangent[i, d]
                if not (boxes_lo[i - 1, d] <= before <= boxes_hi[i - 1, d] and boxes_lo[i, d] <= after <= boxes_hi[i, d]):
                    inside = False
                    break
            if inside:
                break
            reach[i] /= 2
        else:
            reach[i] = 0.0


def through_waypoints(waypoints: np.ndarray, boxes_lo: np.ndarray, boxes_hi: np.ndarray, smoothing: float) -> BezierPath:
    """Cubic segments between consecutive waypoints with C1 joints, their inner control
    points pulled back until they lie in the segment's box. `smoothing` in [0, 0.5] sets
    how far along the neighbouring segments the joint tangents reach (0: polyline)."""
    w = np.asarray(waypoints, dtype=float)
    m = len(w) - 1
    reach = np.zeros(len(w))
    tangent = np.zeros_like(w)
    if m > 1:
        direction = w[2:] - w[:-2]
        norm = np.linalg.norm(direction, axis=1)
        turning = norm >= 1e-12
        inner = np.flatnonzero(turning) + 1
        tangent[inner] = direction[turning] / norm[turning, None]
        lengths = np.linalg.norm(np.diff(w, axis=0), axis=1)
        reach[inner] = smoothing * np.minimum(lengths[inner - 1], lengths[inner])
        _pull_back(w, tangent, reach, inner, np.asarray(boxes_lo, dtype=float), np.asarray(boxes_hi, dtype=float))
    control = np.empty((m, 4, w.shape[1]))
    control[:, 0] = w[:-1]
    control[:, 3] = w[1:]
    control[:, 1] = w[:-1] + reach[:-1, None] * tangent[:-1]
    control[:, 2] = w[1:] - reach[1:, None] * tangent[1:]
    return BezierPath(control)
