"""A plan timed by TOPP-RA and sampled for execution and for files.

The trajectory file (JSON) holds world coordinates sampled at `rate` Hz:
{"t": [...], "object": [[x, y, yaw], ...], "robots": [[[x, y, yaw], [x, y, yaw]], ...],
 "grasp_points": [[x, y], [x, y]], "provenance": {...}} so anyone can check it against the
scene file; the provenance names the scenario, the pair, the planner configuration, the
carry limits and the code that made it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from cograsp_ms.planning.formation import transform_points
from cograsp_ms.planning.plan import Plan
from cograsp_ms.planning.timing import CarryLimits, sample_times, time_parameterise
from cograsp_ms.writing import write_json_atomic


@dataclass(frozen=True)
class TimedTrajectory:
    t: np.ndarray  # (N,)
    object: np.ndarray  # (N, 3)
    robots: np.ndarray  # (N, 2, 3)
    grasp_points: np.ndarray  # (2, 2) world, at the start
    provenance: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def to_json(self) -> dict:
        return {
            "t": self.t.round(4).tolist(),
            "object": self.object.round(5).tolist(),
            "robots": self.robots.round(5).tolist(),
            "grasp_points": self.grasp_points.round(5).tolist(),
            "provenance": self.provenance,
        }

    def write(self, path: str | Path) -> None:
        write_json_atomic(path, self.to_json())


def timed(plan: Plan, rate: float = 50.0, limits: CarryLimits = CarryLimits()) -> TimedTrajectory:
    gridpoints, times, speeds = time_parameterise(plan, limits)
    t, s = sample_times(gridpoints, times, speeds, rate)
    obj, bases = plan.poses(s)
    grasp_points = transform_points(obj[:1], plan.grasp_local)[0]
    info = {**plan.provenance, "pair": list(plan.pair), "carry_limits": asdict(limits), "rate_hz": rate}
    return TimedTrajectory(t, obj, bases, grasp_points, info)
