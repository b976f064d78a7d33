"""Where the two bases are for an object configuration: each base keeps the pose it had
relative to the object at the grasp (a rigid formation)."""

from __future__ import annotations

import numpy as np


def relative_pose(frame, pose) -> np.ndarray:
    """`pose` (x, y, yaw) expressed in `frame` (x, y, yaw)."""
    fx, fy, fyaw = frame
    c, s = np.cos(fyaw), np.sin(fyaw)
    dx, dy = pose[0] - fx, pose[1] - fy
    return np.array([c * dx + s * dy, -s * dx + c * dy, pose[2] - fyaw])


def compose(frames: np.ndarray, offset) -> np.ndarray:
    """World poses (N, 3) of a body at `offset` in each object frame of `frames` (N, 3)."""
    frames = np.atleast_2d(frames)
    c, s = np.cos(frames[:, 2]), np.sin(frames[:, 2])
    x = frames[:, 0] + c * offset[0] - s * offset[1]
    y = frames[:, 1] + s * offset[0] + c * offset[1]
    return np.stack([x, y, frames[:, 2] + offset[2]], axis=1)


def transform_points(frames: np.ndarray, points: np.ndarray) -> np.ndarray:
    """World coordinates (N, P, 2) of object-frame points (P, 2) for each frame (N, 3)."""
    frames = np.atleast_2d(frames)
    c, s = np.cos(frames[:, 2])[:, None], np.sin(frames[:, 2])[:, None]
    x = frames[:, 0, None] + c * points[None, :, 0] - s * points[None, :, 1]
    y = frames[:, 1, None] + s * points[None, :, 0] + c * points[None, :, 1]
    return np.stack([x, y], axis=-1)
