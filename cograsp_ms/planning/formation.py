"""Where the bases are for an object configuration: each base keeps the pose it had
relative to the object at the grasp (a rigid formation), possibly swung about its
grasped handle by an angle beta and moved along the line to it by rho (formation
flexibility)."""

from __future__ import annotations

import numpy as np


def relative_pose(frame, pose) -> np.ndarray:
    """`pose` (x, y, yaw) expressed in `frame` (x, y, yaw); both may be (N, 3) arrays."""
    frame, pose = np.asarray(frame, dtype=float), np.asarray(pose, dtype=float)
    c, s = np.cos(frame[..., 2]), np.sin(frame[..., 2])
    dx, dy = pose[..., 0] - frame[..., 0], pose[..., 1] - frame[..., 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, pose[..., 2] - frame[..., 2]], axis=-1)


def compose(frames: np.ndarray, offset) -> np.ndarray:
    """World poses (N, 3) of a body at `offset` in each object frame of `frames` (N, 3)."""
    frames, offset = np.atleast_2d(frames), np.asarray(offset, dtype=float)
    c, s = np.cos(frames[:, 2]), np.sin(frames[:, 2])
    x = frames[:, 0] + c * offset[..., 0] - s * offset[..., 1]
    y = frames[:, 1] + s * offset[..., 0] + c * offset[..., 1]
    return np.stack([x, y, frames[:, 2] + offset[..., 2]], axis=1)


def flexed(offset, anchor, beta, rho=0.0) -> np.ndarray:
    """A base's pose in the object frame, (3,) or (N, 3) for arrays of angles or radial
    moves, after swinging by `beta` about the grasped handle at `anchor` (object frame) and
    moving `rho` along the line to it (positive: away from the handle, within the reach
    annulus): it keeps facing the handle."""
    beta, rho = np.broadcast_arrays(np.asarray(beta, dtype=float), np.asarray(rho, dtype=float))
    dx, dy = offset[0] - anchor[0], offset[1] - anchor[1]
    scale = 1.0 + rho / np.sqrt(dx * dx + dy * dy)  # as plan.py's compiled placement computes it
    c, s = scale * np.cos(beta), scale * np.sin(beta)
    return np.stack([anchor[0] + c * dx - s * dy, anchor[1] + s * dx + c * dy, offset[2] + beta], axis=-1)


def transform_points(frames: np.ndarray, points: np.ndarray) -> np.ndarray:
    """World coordinates (N, P, 2) of object-frame points (P, 2) for each frame (N, 3)."""
    frames = np.atleast_2d(frames)
    c, s = np.cos(frames[:, 2])[:, None], np.sin(frames[:, 2])[:, None]
    x = frames[:, 0, None] + c * points[None, :, 0] - s * points[None, :, 1]
    y = frames[:, 1, None] + s * points[None, :, 0] + c * points[None, :, 1]
    return np.stack([x, y], axis=-1)
