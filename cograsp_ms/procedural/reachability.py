"""Is a generated floor plan traversable at all? The planner's answer on a sample.

A plan is kept when, for some table, a reference object (a shipped one by default) has
a feasible pair at the first yaw: the planner finds a verified trajectory for two of
its candidates. Pairs are taken in index order through the planner's screens, whose
single-robot check runs once per candidate reached (lazily), so only pairs of candidates
that can each carry the object alone are planned.
"""

from __future__ import annotations

from itertools import combinations

from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.planning.planner import TransportPlanner
from cograsp_ms.scenario import Scenario

PAIR_BUDGET = 40
"""Pairs planned per table before the sample counts as failed."""


def feasible_pair(scene: str, obj: str, table: int, yaw_index: int = 0, budget: int = PAIR_BUDGET) -> tuple[int, int] | None:
    """A planner-feasible pair (i, j) of the scenario, or None if none was found in `budget` plans."""
    scenario = Scenario.load(scene, obj, table, yaw_index)
    planner = TransportPlanner(scenario, grasp_candidates(scenario))
    planned = 0
    for i, j in combinations(range(len(planner.candidates)), 2):
        if planned >= budget:
            break
        if planner.screen(i, j) is not None:
            continue
        planned += 1
        if planner.plan(i, j)[0] is not None:
            return i, j
    return None


def reachable_table(scene: str, obj: str, tables: int) -> tuple[int, tuple[int, int]] | None:
    """(table, feasible pair) of the first table with a feasible pair, or None."""
    for table in range(tables):
        pair = feasible_pair(scene, obj, table)
        if pair is not None:
            return table, pair
    return None
