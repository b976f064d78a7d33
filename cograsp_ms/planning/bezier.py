"""Piecewise cubic Bezier curves in the object's configuration space (x, y, yaw).

Each segment has four control points; consecutive segments meet with equal control-point
differences (C1), and the first and last differences are zero (zero velocity at both
ends), as in the paper's constraints (Appendix B).
"""

from __future__ import annotations

from dataclasses import dataclass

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
        s = np.clip(np.asarray(s, dtype=float), 0, self.segments)
        k = np.minimum(s.astype(int), self.segments - 1)
        u = (s - k)[..., None]
        c = self.control[k]
        return ((1 - u) ** 3) * c[..., 0, :] + 3 * ((1 - u) ** 2) * u * c[..., 1, :] + 3 * (1 - u) * u**2 * c[..., 2, :] + u**3 * c[..., 3, :]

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


def through_waypoints(waypoints: np.ndarray, boxes_lo: np.ndarray, boxes_hi: np.ndarray, smoothing: float) -> BezierPath:
    """Cubic segments between consecutive waypoints with C1 joints, their inner control
    points pulled back until they lie in the segment's box. `smoothing` in [0, 0.5] sets
    how far along the neighbouring segments the joint tangents reach (0: polyline)."""
    w = np.asarray(waypoints, dtype=float)
    m = len(w) - 1
    reach = np.zeros(len(w))
    tangent = np.zeros_like(w)
    for k in range(1, m):
        direction = w[k + 1] - w[k - 1]
        norm = np.linalg.norm(direction)
        if norm < 1e-12:
            continue
        tangent[k] = direction / norm
        reach[k] = smoothing * min(np.linalg.norm(w[k] - w[k - 1]), np.linalg.norm(w[k + 1] - w[k]))
        for _ in range(12):  # halve until both control points sit inside their boxes
            before, after = w[k] - reach[k] * tangent[k], w[k] + reach[k] * tangent[k]
            if np.all(before >= boxes_lo[k - 1]) and np.all(before <= boxes_hi[k - 1]) and np.all(after >= boxes_lo[k]) and np.all(after <= boxes_hi[k]):
                break
            reach[k] /= 2
        else:
            reach[k] = 0.0
    control = np.empty((m, 4, w.shape[1]))
    control[:, 0] = w[:-1]
    control[:, 3] = w[1:]
    control[:, 1] = w[:-1] + reach[:-1, None] * tangent[:-1]
    control[:, 2] = w[1:] - reach[1:, None] * tangent[1:]
    return BezierPath(control)
