"""A planned transport: the configuration path q(s) = (object x, y, yaw, swing of each
base, radial move of each base) as cubic Bezier segments, and where that puts the bases:
two for a pair, three for a team of three.

Each base sits at its grasp-time pose relative to the object, swung about its grasped
handle by its swing angle and moved along the line to the handle by its radial move
(both zero all along for a rigid formation).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numba
import numpy as np

from cograsp_ms.planning.bezier import BezierPath
from cograsp_ms.planning.verify import MAX_STEP, MAX_TURN, Check, check_samples
from cograsp_ms.scenario import Scenario


@numba.njit(cache=True)
def _placed(q, offsets, anchors, out):
    for n in range(q.shape[0]):
        fc, fs = np.cos(q[n, 2]), np.sin(q[n, 2])
        robots = offsets.shape[0]
        for k in range(robots):
            beta = q[n, 3 + k]
            dx, dy = offsets[k, 0] - anchors[k, 0], offsets[k, 1] - anchors[k, 1]
            scale = 1.0 + q[n, 3 + robots + k] / np.sqrt(dx * dx + dy * dy)
            c, s = scale * np.cos(beta), scale * np.sin(beta)
            x, y = anchors[k, 0] + c * dx - s * dy, anchors[k, 1] + s * dx + c * dy
            out[n, k, 0] = q[n, 0] + fc * x - fs * y
            out[n, k, 1] = q[n, 1] + fs * x + fc * y
            out[n, k, 2] = q[n, 2] + (offsets[k, 2] + beta)


@numba.njit(cache=True)
def _samples(control, offsets, grasp_local, max_step, max_turn):
    """Plan.sample: each segment gets enough evenly spaced parameters that the bounds on its
    derivative (3 x its control-point differences) keep every centre within max_step and
    every yaw within max_turn between samples, 5 % to spare; the path's end last. A base's
    arm to its handle is taken at its longest (its largest radial move on the path)."""
    robots = offsets.shape[0]
    arms = np.empty(robots)
    radius = -np.inf
    for k in range(robots):
        dx, dy = offsets[k, 0] - grasp_local[k, 0], offsets[k, 1] - grasp_local[k, 1]
        arms[k] = np.sqrt(dx * dx + dy * dy) + max(np.abs(control[:, :, 3 + robots + k]).max(), 0.0)
        radius = max(radius, np.sqrt(grasp_local[k, 0] * grasp_local[k, 0] + grasp_local[k, 1] * grasp_local[k, 1]) + arms[k])
    segments = control.shape[0]
    n = np.empty(segments, dtype=np.int64)
    for s in range(segments):
        speed, turn = -np.inf, -np.inf
        for j in range(3):
            a, b = control[s, j], control[s, j + 1]
            d0, d1, d2 = abs(b[0] - a[0]), abs(b[1] - a[1]), abs(b[2] - a[2])
            sweep, swing = -np.inf, -np.inf  # the fastest base's motion on the object: its arc and radial move, its angle
            for k in range(robots):
                d = abs(b[3 + k] - a[3 + k])
                sweep, swing = max(sweep, d * arms[k] + abs(b[3 + robots + k] - a[3 + robots + k])), max(swing, d)
            speed = max(speed, np.sqrt(d0 * d0 + d1 * d1) + radius * d2 + sweep)
            turn = max(turn, d2 + swing)
        n[s] = max(int(np.ceil(max(3.0 * speed / max_step, 3.0 * turn / max_turn) * 1.05)), 1)
    out = np.empty(n.sum() + 1)
    p = 0
    for s in range(segments):
        for i in range(n[s]):
            out[p] = s + i / n[s]
            p += 1
    out[p] = float(segments)
    return out


def placed_bases(q: np.ndarray, offsets: np.ndarray, anchors: np.ndarray) -> np.ndarray:
    """World poses (N, R, 3) of the R bases for configurations q (N, 3 + 2R) (object x, y,
    yaw, swing of each base, radial move of each base): formation.py's `compose` of each
    object frame with the base's offset `flexed` about its handle, in one compiled pass (the dense check places thousands
    per plan; formation.py stays free of numba, the scenario imports it)."""
    robots = len(offsets)
    q = np.ascontiguousarray(q, dtype=float).reshape(-1, 3 + 2 * robots)
    out = np.empty((len(q), robots, 3))
    _placed(q, np.ascontiguousarray(offsets, dtype=float), np.ascontiguousarray(anchors, dtype=float), out)
    return out


@dataclass
class Plan:
    """A verified transport of the object from its table to the goal."""

    pair: tuple[int, ...]
    """The candidates, robot 0's first: a pair, or a team of three."""
    path: BezierPath  # dim 3 + 2R: object (x, y, yaw), swing angle of each base, radial move of each base
    offsets: np.ndarray  # (R, 3) bases in the object frame at the grasp (unflexed)
    grasp_local: np.ndarray  # (R, 2) grasped handles in the object frame
    boxes: list = field(default_factory=list)  # convex regions (lo, hi) of the path's segments
    provenance: dict = field(default_factory=dict)  # scenario, planner configuration, code (provenance.py)

    @property
    def swings(self) -> bool:
        """Does some base swing about its handle anywhere?"""
        return bool(np.any(np.abs(self.path.control[..., 3 : 3 + len(self.offsets)]) > 1e-9))

    @property
    def flexes(self) -> bool:
        """Does the formation flex anywhere (some base swings or moves along its arm)?"""
        return bool(np.any(np.abs(self.path.control[..., 3:]) > 1e-9))

    def swapped(self) -> Plan:
        """The same motion with the two robots' roles exchanged (a pair's)."""
        return self.reordered([1, 0])

    def reordered(self, order) -> Plan:
        """The same motion with robot k playing the part of robot order[k]."""
        robots = len(self.offsets)
        order = [int(k) for k in order]
        columns = [0, 1, 2, *(3 + k for k in order), *(3 + robots + k for k in order)]
        return replace(
            self,
            pair=tuple(self.pair[k] for k in order),
            path=BezierPath(self.path.control[..., columns]),
            offsets=self.offsets[order].copy(),
            grasp_local=self.grasp_local[order].copy(),
            boxes=[(lo[columns], hi[columns]) for lo, hi in self.boxes],
        )

    def sample(self, max_step: float = MAX_STEP, max_turn: float = MAX_TURN) -> np.ndarray:
        """Path parameters dense enough that no centre moves more than max_step and no yaw
        more than max_turn between samples."""
        return _samples(
            np.ascontiguousarray(self.path.control, dtype=float),
            np.ascontiguousarray(self.offsets, dtype=float),
            np.ascontiguousarray(self.grasp_local, dtype=float),
            float(max_step),
            float(max_turn),
        )

    def poses(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Object frames (N, 3) and base poses (N, R, 3) at path parameters s."""
        return self.placed(self.path(s))

    def placed(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Object frames (N, 3) and base poses (N, R, 3) of configurations q (N, 3 + 2R)."""
        return q[:, :3], placed_bases(q, self.offsets, self.grasp_local)

    def verify(self, scenario: Scenario) -> Check:
        """Independent dense check (shapely) with the clearance measured."""
        obj, bases = self.poses(self.sample())
        return check_samples(scenario, obj, bases, self.grasp_local)
