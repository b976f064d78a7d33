"""The feasibility oracle S(G_i, G_j) of a scenario, with trajectories on demand.

The robots are identical, so S is symmetric: each unordered pair is planned once, as
(i, j) with i < j, and the label copied to (j, i); a plan for (j, i) is the same motion
with the robots' roles swapped. The diagonal and same-handle pairs are 0.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from cograsp_ms.candidates import Candidate, grasp_candidates
from cograsp_ms.planning.planner import FAST, Plan, PlannerConfig, TransportPlanner
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario


@dataclass
class Labels:
    candidates: list[Candidate]
    S: np.ndarray  # (m, m) uint8
    reasons: dict[Reason, int]  # how many unordered pairs ended with each reason
    seconds: float
    provenance: dict = field(default_factory=dict)
    codes: np.ndarray | None = None  # (m, m) int8: Reason.code of every ordered pair

    def to_json(self) -> dict:
        return {
            "candidates": [c.as_list() for c in self.candidates],
            "S": self.S.astype(int).tolist(),
            "reasons": {str(r): n for r, n in self.reasons.items()},
            "provenance": self.provenance,
        }


class FeasibilityOracle:
    def __init__(self, scenario: Scenario, config: PlannerConfig = FAST, candidates: list[Candidate] | None = None):
        self.scenario = scenario
        self.candidates = grasp_candidates(scenario) if candidates is None else candidates
        self.planner = TransportPlanner(scenario, self.candidates, config)

    def label_all(self, progress=None) -> Labels:
        start = time.perf_counter()
        m = len(self.candidates)
        S = np.zeros((m, m), dtype=np.uint8)
        codes = np.full((m, m), Reason.SAME_HANDLE.code, dtype=np.int8)
        reasons: dict[Reason, int] = {}
        for i in range(m):
            for j in range(i + 1, m):
                plan, reason = self.planner.plan(i, j)
                S[i, j] = S[j, i] = plan is not None
                codes[i, j] = codes[j, i] = reason.code
                reasons[reason] = reasons.get(reason, 0) + 1
            if progress is not None:
                progress(i)
        return Labels(self.candidates, S, reasons, time.perf_counter() - start, self.planner.provenance, codes)

    def screen(self, i: int, j: int) -> Reason | None:
        """The planner's screens of the pair (TransportPlanner.screen; symmetric)."""
        return self.planner.screen(min(i, j), max(i, j))

    def plan(self, i: int, j: int, *more: int) -> tuple[Plan | None, Reason]:
        """The plan of the ordered pair: robot 0 takes candidate i, robot 1 candidate j; or
        of a team of three (robot k takes the k-th), planned in the order given."""
        if more:
            return self.planner.plan(i, j, *more)
        if i > j:
            plan, reason = self.planner.plan(j, i)
            return (None if plan is None else plan.swapped()), reason
        return self.planner.plan(i, j)
