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
from cograsp_ms.reasons import FEASIBLE_CODES, Reason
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


@dataclass
class TeamLabels:
    """Every unordered triple (a < b < c) of candidates on three different handles, with the
    planner's verdict: what a three-robot scenario's ranking is measured against."""

    candidates: list[Candidate]
    triples: np.ndarray  # (n, 3) int32
    codes: np.ndarray  # (n,) int8: Reason.code of each
    seconds: float
    provenance: dict = field(default_factory=dict)

    @property
    def feasible(self) -> np.ndarray:
        """(n,) bool."""
        return np.isin(self.codes, FEASIBLE_CODES)

    def reasons(self) -> dict[str, int]:
        values, counts = np.unique(self.codes, return_counts=True)
        return {str(Reason.from_code(v)): int(n) for v, n in zip(values, counts)}


def eligible_triples(handle: np.ndarray) -> np.ndarray:
    """(n, 3) int32: every a < b < c of candidates on three different handles, in order."""
    m = len(handle)
    pairs = np.argwhere(np.triu(handle[:, None] != handle[None, :], 1))
    out = []
    for a, b in pairs:  # pairs come in (a, b) order: the triples too
        c = np.arange(b + 1, m)
        c = c[(handle[c] != handle[a]) & (handle[c] != handle[b])]
        out.append(np.column_stack([np.full(len(c), a), np.full(len(c), b), c]))
    return np.concatenate(out).astype(np.int32) if out else np.zeros((0, 3), dtype=np.int32)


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

    def label_triples(self, limit: int | None = None, seed=0, progress=None) -> TeamLabels:
        """Plan every unordered triple on three different handles (robot k takes the k-th
        index), or, where there are more than `limit`, a uniform sample of `limit` of them
        drawn with `seed`; `progress(done, total)` now and then. The robots are identical
        and a team's formation is rigid, so one order of a triple stands for all six."""
        start = time.perf_counter()
        triples = eligible_triples(np.array([c.handle for c in self.candidates], dtype=np.int64))
        if limit is not None and len(triples) > limit:
            triples = triples[np.sort(np.random.default_rng(seed).choice(len(triples), size=limit, replace=False))]
        codes = np.empty(len(triples), dtype=np.int8)
        for n, ids in enumerate(triples.tolist()):
            codes[n] = self.planner.plan(*ids)[1].code
            if progress is not None and (n % 1000 == 999 or n == len(triples) - 1):
                progress(n + 1, len(triples))
        return TeamLabels(self.candidates, triples, codes, time.perf_counter() - start, self.planner.provenance)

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
