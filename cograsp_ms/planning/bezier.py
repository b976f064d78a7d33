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
    if m > 1:
        direction = w[2:] - w[:-2]
        norm = np.linalg.norm(direction, axis=1)
        turning = norm >= 1e-12
        inner = np.flatnonzero(turning) + 1
        tangent[inner] = direction[turning] / norm[turning, None]
        lengths = np.linalg.norm(np.diff(w, axis=0), axis=1)
        reach[inner] = smoothing * np.minimum(lengths[inner - 1], lengths[inner])
        # halve (up to 12 times, else drop) until both control points sit inside their boxes
        settled = np.zeros(len(inner), dtype=bool)
        for _ in range(12):
            before = w[inner] - reach[inner, None] * tangent[inner]
            after = w[inner] + reach[inner, None] * tangent[inner]
            settled |= (np.all((before >= boxes_lo[inner - 1]) & (before <= boxes_hi[inner - 1]), axis=1)
                        & np.all((after >= boxes_lo[inner]) & (after <= boxes_hi[inner]), axis=1))  # fmt: skip
            if settled.all():
                break
            reach[inner[~settled]] /= 2
        reach[inner[~settled]] = 0.0
    control = np.empty((m, 4, w.shape[1]))
    control[:, 0] = w[:-1]
    control[:, 3] = w[1:]
    control[:, 1] = w[:-1] + reach[:-1, None] * tangent[:-1]
    control[:, 2] = w[1:] - reach[1:, None] * tangent[1:]
    return BezierPath(control)
