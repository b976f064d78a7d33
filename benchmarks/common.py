"""What the benchmarks share: the scenes they sample, which pairs they plan or run, and the
provenance their JSON carries so a number can be traced to the code that measured it."""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from cograsp_ms import specs
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.planning.plan import Plan
from cograsp_ms.planning.planner import FAST, PlannerConfig, TransportPlanner
from cograsp_ms.provenance import provenance as package_provenance
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario

TRAINING_SCENARIOS = [("train_a", "long_bar"), ("train_b", "rect_panel"), ("train_a", "rect_panel"), ("train_b", "long_bar")]
SHIPPED = [
    ("train_a", "long_bar"),
    ("train_b", "rect_panel"),
    ("train_a", "rect_panel"),
    ("train_b", "long_bar"),
    ("eval", "t_panel"),
    ("eval", "triangle"),
    ("eval", "asym_panel"),
    ("lab", "lab_bar"),
    ("train_a", "long_bar"),
    ("eval", "triangle"),
]
TIGHT = [
    ("tight_door", "rect_panel"),
    ("tight_corner", "rect_panel"),
    ("l_corridor", "lab_bar"),
    ("tight_door", "l_panel"),
    ("tight_corner", "l_panel"),
    ("l_corridor", "long_bar"),
    ("tight_door", "rect_panel"),
    ("tight_corner", "rect_panel"),
    ("l_corridor", "lab_bar"),
    ("l_corridor", "rect_panel"),
]
"""The tight scenes (assets/scenes): `tight_door`, a 0.73 m door through a 0.3 m wall, and
`tight_corner`, a 0.73 m door through a 0.4 m wall next to a side wall, both 10 cm wider
than rect_panel's 0.63 m across its handles and with tables close to the wall; and
`l_corridor`, a 0.9 m L-shaped corridor ending in a 0.7 m door."""
TEAMS = [("hall", "heavy_tray"), ("hall", "heavy_beam"), ("train_a", "heavy_beam"), ("train_b", "heavy_beam")]
"""Objects only three robots carry (assets/objects: the 1.3 kg `heavy_tray`, whose handles no
pair holds by friction, and the 1.4 kg `heavy_beam`, over two arms' payload), in the `hall`
(a 2.4 m opening: the tray's formation of three spans about 2 m) and the training scenes
(1.3 m doors, which the beam's formations pass)."""
TEAM_DOORS = [("hall_door", "heavy_tray"), ("hall_gap", "heavy_tray"), ("hall_narrow", "heavy_tray")]
"""Where teams of three must swing: the tray's rigid formation of three (about 2 m across)
through the 1.8, 1.6 and 1.5 m doors of the hall variants (execute_agreement.py --robots 3
--swinging, planner.PlannerConfig.team_swing)."""
RADIAL_SCENES = [("dead_end", "lab_bar"), ("dead_end", "long_bar")]
"""Where pairs need the radial refinement: the dead_end corridor, whose end stands closer
past the goal than an end-grasping formation reaches (benchmarks/execute_agreement.py --radial)."""
TIGHT_CLEARANCE = 0.02
"""A plan passing anything closer than this (m) counts as tight: the executions weigh such
pairs up, with swinging pairs and fallback-lattice candidates, where physics and plan part."""


def random_scenario(entry: tuple[str, str], rng: np.random.Generator) -> Scenario:
    """The (scene, object) entry at a random table and yaw of its scene."""
    scene, obj = entry
    spec = specs.load_scene(scene)
    return Scenario.load(scene, obj, int(rng.integers(len(spec.tables))), int(rng.integers(spec.orientations)))


def needs_planning(planner: TransportPlanner, robots: int = 2, rng: np.random.Generator | None = None, limit: int = 4000) -> list[tuple[int, ...]]:
    """Unordered pairs (i < j) that no screen but the single-robot one rules out; for
    three robots, such triples (i < j < k) among `limit` drawn at random with `rng` (a
    scenario has up to m^3 / 6 of them)."""
    m = len(planner.candidates)
    if robots == 2:
        teams = itertools.combinations(range(m), 2)
    else:
        teams = {tuple(sorted(rng.choice(m, size=robots, replace=False).tolist())) for _ in range(limit)} if m >= robots else set()
        teams = sorted(teams)
    return [ids for ids in teams if planner.screen(*ids) in (None, Reason.SINGLE_ROBOT_BLOCKED)]


class Sample(NamedTuple):
    """A planner-feasible pair (or triple) and what its sampling weight was made of."""

    scenario: Scenario
    oracle: FeasibilityOracle
    ids: tuple[int, ...]
    plan: Plan
    clearance_m: float
    """The plan's smallest gap to anything (Plan.verify)."""
    fallback: bool
    """Is any candidate planned on the fallback lattice?"""


def feasible_pairs(
    entries,
    rng: np.random.Generator,
    only: Reason | None = None,
    tries: int = 40,
    per_scenario: int = 3,
    robots: int = 2,
    config: PlannerConfig = FAST,
):
    """Endless Samples of pairs (or triples, `robots` = 3) feasible for a planner of `config`,
    the entries taken in turn at a random table and yaw each: up to `tries` random pairs that
    need planning are planned, and up to `per_scenario` of the feasible ones (with `only`,
    e.g. OK_SWING, those planned for that reason) are drawn, weighted towards tight plans
    (clearance under TIGHT_CLEARANCE), flexing formations and fallback-lattice candidates; a
    pair is yielded once."""
    seen = set()
    for draw in itertools.count():
        scenario = random_scenario(entries[draw % len(entries)], rng)
        oracle = FeasibilityOracle(scenario, config)
        eligible = needs_planning(oracle.planner, robots, rng)
        found = []
        for k in rng.permutation(len(eligible))[:tries]:
            ids = eligible[k]
            plan, reason = oracle.plan(*ids)
            key = (scenario.scene.name, scenario.obj.name, scenario.table, round(scenario.yaw, 6), *ids)
            if plan is not None and (only is None or reason == only) and key not in seen:
                seen.add(key)
                fallback = any(oracle.planner.on_fine_lattice(i) for i in ids)
                found.append(Sample(scenario, oracle, ids, plan, plan.verify(scenario).min_clearance_m, fallback))
        if not found:
            continue
        weights = np.array([1.0 + 3 * (f.clearance_m < TIGHT_CLEARANCE) + 2 * f.plan.flexes + 2 * f.fallback for f in found])
        for k in rng.choice(len(found), size=min(per_scenario, len(found)), replace=False, p=weights / weights.sum()):
            yield found[k]


def pair_row(scenario: Scenario, *ids: int) -> dict:
    """The fields every benchmark row starts with: which scenario and which pair (or triple)."""
    return dict(scene=scenario.scene.name, object=scenario.obj.name, table=scenario.table, yaw=round(scenario.yaw, 4), pair=list(ids))


def provenance(config: PlannerConfig = FAST, **options) -> dict:
    """The package's provenance (code, dependencies, planner configuration) and any other
    options the numbers depend on."""
    return package_provenance(planner_config=config, **options)
