"""Forward and inverse kinematics of a serial chain read from the robot's URDF.

Why our own solver: the planner and the candidate filter ask "can the arm reach this
handle at 0.45 m with the gripper horizontal?" thousands of times with no simulator
running, and must answer the same as the simulated robot. Reading the chain from the one
URDF the agent loads keeps both in step; a batched damped-least-squares solve with fixed
seeds keeps it fast and deterministic.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle_matrices(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about a fixed unit axis (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    s = np.sin(angles)[..., None, None]
    c = np.cos(angles)[..., None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def rotation_log(rot: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) of rotation matrices (..., 3, 3)."""
    cos = np.clip((np.trace(rot, axis1=-2, axis2=-1) - 1) / 2, -1.0, 1.0)
    angle = np.arccos(cos)
    w = np.stack(
        [rot[..., 2, 1] - rot[..., 1, 2], rot[..., 0, 2] - rot[..., 2, 0], rot[..., 1, 0] - rot[..., 0, 1]],
        axis=-1,
    )
    sin = np.sin(angle)
    small = sin < 1e-6
    scale = np.where(small, 0.5, angle / (2 * np.where(small, 1.0, sin)))
    vec = w * scale[..., None]
    # Near 180 degrees the antisymmetric part vanishes: take the axis from the symmetric part.
    flip = small & (cos < 0)
    if np.any(flip):
        sym = (rot[flip] + np.eye(3)) / 2
        axis = sym[np.arange(len(sym)), np.argmax(np.diagonal(sym, axis1=-2, axis2=-1), axis=-1)]
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        vec[flip] = axis * np.pi
    return vec


@dataclass(frozen=True)
class ChainJoint:
    name: str
    kind: str  # "revolute", "continuous", "prismatic" or "fixed"
    origin: np.ndarray  # (4, 4) child frame in parent frame at q = 0
    axis: np.ndarray  # (3,) in the child frame
    lower: float
    upper: float


@dataclass(frozen=True)
class IKResult:
    """Outcome of an IK query; `q` is None when the pose is unreachable."""

    q: np.ndarray | None
    position_error: float
    rotation_error: float

    @property
    def reachable(self) -> bool:
        return self.q is not None


class SerialChain:
    """The joints from `root_link` to `tip_link` of a URDF, with batched FK and IK."""

    def __init__(self, urdf_path: str | Path, root_link: str, tip_link: str):
        tree = ET.parse(str(urdf_path))
        by_child = {j.find("child").get("link"): j for j in tree.getroot().iter("joint")}
        joints: list[ChainJoint] = []
        link = tip_link
        while link != root_link:
            if link not in by_child:
                raise ValueError(f"{urdf_path}: no joint chain from {root_link!r} to {tip_link!r}")
            node = by_child[link]
            joints.append(self._parse_joint(node))
            link = node.find("parent").get("link")
        self.joints = joints[::-1]
        self.active = [j for j in self.joints if j.kind != "fixed"]
        self.joint_names = [j.name for j in self.active]
        self.lower = np.array([j.lower for j in self.active])
        self.upper = np.array([j.upper for j in self.active])

    @staticmethod
    def _parse_joint(node: ET.Element) -> ChainJoint:
        origin = node.find("origin")
        xyz = np.array([float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()])
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        frame = np.eye(4)
        frame[:3, :3] = _rpy_matrix(*rpy)
        frame[:3, 3] = xyz
        axis_node = node.find("axis")
        axis = np.array([float(v) for v in (axis_node.get("xyz") if axis_node is not None else "1 0 0").split()])
        limit = node.find("limit")
        kind = node.get("type")
        if kind == "continuous" or limit is None:
            lower, upper = -np.inf, np.inf
        else:
            lower, upper = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
        return ChainJoint(node.get("name"), kind, frame, axis / np.linalg.norm(axis), lower, upper)

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tip poses (B, 4, 4) plus every active joint's world axis and origin (B, n, 3)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        batch = q.shape[0]
        pose = np.broadcast_to(np.eye(4), (batch, 4, 4)).copy()
        axes, origins = [], []
        k = 0
        for joint in self.joints:
            pose = pose @ joint.origin
            if joint.kind == "fixed":
                continue
            axes.append(pose[:, :3, :3] @ joint.axis)
            origins.append(pose[:, :3, 3].copy())
            motion = np.broadcast_to(np.eye(4), (batch, 4, 4)).copy()
            if joint.kind == "prismatic":
                motion[:, :3, 3] = q[:, k, None] * joint.axis
            else:
                motion[:, :3, :3] = _axis_angle_matrices(joint.axis, q[:, k])
            pose = pose @ motion
            k += 1
        return pose, np.stack(axes, axis=1), np.stack(origins, axis=1)

    def tip_pose(self, q: np.ndarray) -> np.ndarray:
        return self.forward(q)[0]

    def inverse(
        self,
        target: np.ndarray,
        seeds: np.ndarray,
        position_tolerance: float = 1e-3,
        rotation_tolerance: float = 1e-2,
        iterations: int = 150,
        damping: float = 1e-2,
    ) -> IKResult:
        """Damped least squares from every seed at once, clamped to the joint limits.

        Returns the converged solution closest to the first seed (the caller's preferred
        posture), or an unreachable result with the smallest error seen.
        """
        q = np.clip(np.atleast_2d(np.asarray(seeds, dtype=float)), self.lower, self.upper)
        for _ in range(iterations):
            pose, axes, origins = self.forward(q)
            pos_err = target[:3, 3] - pose[:, :3, 3]
            rot_err = rotation_log(target[:3, :3] @ np.swapaxes(pose[:, :3, :3], -1, -2))
            err = np.concatenate([pos_err, rot_err], axis=1)
            if np.linalg.norm(pos_err[0]) < 0.01 * position_tolerance and np.linalg.norm(rot_err[0]) < 0.01 * rotation_tolerance:
                break  # the preferred seed has converged: the others cannot win
            jac = self._jacobian(pose[:, :3, 3], axes, origins)
            jjt = jac @ np.swapaxes(jac, -1, -2) + damping**2 * np.eye(6)
            dq = np.swapaxes(jac, -1, -2) @ np.linalg.solve(jjt, err[..., None])
            q = np.clip(q + dq[..., 0], self.lower, self.upper)
        pose = self.tip_pose(q)
        pos_norm = np.linalg.norm(target[:3, 3] - pose[:, :3, 3], axis=1)
        rot_norm = np.linalg.norm(rotation_log(target[:3, :3] @ np.swapaxes(pose[:, :3, :3], -1, -2)), axis=1)
        ok = (pos_norm <= position_tolerance) & (rot_norm <= rotation_tolerance)
        if not np.any(ok):
            best = int(np.argmin(pos_norm + 0.1 * rot_norm))
            return IKResult(None, float(pos_norm[best]), float(rot_norm[best]))
        candidates = np.flatnonzero(ok)
        best = candidates[np.argmin(np.linalg.norm(q[candidates] - q[0], axis=1))]
        return IKResult(q[best].copy(), float(pos_norm[best]), float(rot_norm[best]))

    def _jacobian(self, tip: np.ndarray, axes: np.ndarray, origins: np.ndarray) -> np.ndarray:
        kinds = np.array([j.kind == "prismatic" for j in self.active])
        lin = np.where(kinds[None, :, None], axes, np.cross(axes, tip[:, None, :] - origins))
        ang = np.where(kinds[None, :, None], 0.0, axes)
        return np.concatenate([np.swapaxes(lin, 1, 2), np.swapaxes(ang, 1, 2)], axis=1)
