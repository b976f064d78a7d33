"""What the execution benchmarks share: which planner-feasible pairs they run, and the
provenance their JSON carries so a number can be traced to the code that measured it."""

from __future__ import annotations

import subprocess
from dataclasses import asdict
from pathlib import Path

import numpy as np

import cograsp_ms
from cograsp_ms import specs
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.planning.planner import FAST, PlannerConfig
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario

TRAINING_SCENARIOS = [("train_a", "long_bar"), ("train_b", "rect_panel"), ("train_a", "rect_panel"), ("train_b", "long_bar")]
REPO = Path(__file__).resolve().parent.parent


def feasible_pairs(rng: np.random.Generator, swinging: bool = False):
    """Endless (scenario, oracle, i, j, plan) of planner-feasible pairs, one per draw, the
    training scenarios taken in turn: each draw picks a random table and yaw and tries
    random ordered pairs until one is feasible (with `swinging`, only pairs the
    refinement plans with a swing); a scenario without one is drawn again."""
    found = 0
    while True:
        scene, obj = TRAINING_SCENARIOS[found % len(TRAINING_SCENARIOS)]
        spec = specs.load_scene(scene)
        scenario = Scenario.load(scene, obj, int(rng.integers(len(spec.tables))), int(rng.integers(spec.orientations)))
        oracle = FeasibilityOracle(scenario)
        m = len(oracle.candidates)
        for _ in range(5000 if swinging else 200):
            i, j = (int(v) for v in rng.choice(m, size=2, replace=False))
            plan, reason = oracle.plan(i, j)
            if plan is not None and (reason == Reason.OK_SWING or not swinging):
                yield scenario, oracle, i, j, plan
                found += 1
                break


def provenance(config: PlannerConfig = FAST, **options) -> dict:
    """Git commit (and whether tracked files differ from it), package version, planner
    configuration and any other options the numbers depend on."""
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {"git_commit": _git("rev-parse", "HEAD"), "git_dirty": None if status is None else bool(status),
            "version": cograsp_ms.__version__, "planner_config": asdict(config), **options}  # fmt: skip


def _git(*args: str) -> str | None:
    """Output of a git command in the checkout; None outside a git checkout."""
    try:
        return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
