"""Planner vs physics: how many planner-feasible pairs really succeed in full physics.

Samples planner-feasible pairs from the tight scenes and from the shipped training scenes
(common.feasible_pairs: weighted towards plans that pass closer than 2 cm, swinging pairs
and fallback-lattice candidates) and executes each in CoGraspTransport-v1 on the CPU
backend (no rendering), the executor's closed loop on the object on. Prints one JSON
object with, per half and over both, the success rate, every failure with its reason and
plan clearance, and the largest measured errors against the planner's clearances; each
run goes to stderr as it ends. With --swinging only pairs planned with a swing are run;
with --radial only pairs that need the radial refinement (planner.RADIAL: a base in or out
along its arm), from the tight scenes and common.RADIAL_SCENES instead of the training ones.
With --robots 3 it runs planner-feasible triples instead, of the objects only three robots
carry (common.TEAMS), one half ("teams") of --teams runs; with --swinging too, triples the
planner lets two bases swing for (PlannerConfig.team_swing) through common.TEAM_DOORS.
Run: .venv/bin/python benchmarks/execute_agreement.py [--tight 40] [--shipped 20] [--seed 0] [--swinging | --radial]
     .venv/bin/python benchmarks/execute_agreement.py --robots 3 [--teams 30] [--seed 0] [--swinging]
"""

import argparse
import itertools
import json
import sys
import time
from dataclasses import replace

import numpy as np

from cograsp_ms.execution import execute_team
from cograsp_ms.planning.planner import FAST, RADIAL
from cograsp_ms.reasons import Reason
from common import RADIAL_SCENES, TEAM_DOORS, TEAMS, TIGHT, TIGHT_CLEARANCE, TRAINING_SCENARIOS, feasible_pairs, pair_row, provenance


def run_half(entries, n: int, rng: np.random.Generator, only: Reason | None, robots: int = 2, config=FAST) -> list[dict]:
    runs = []
    for s in itertools.islice(feasible_pairs(entries, rng, only, robots=robots, config=config), n):
        result, _ = execute_team(s.scenario, s.ids, oracle=s.oracle)
        runs.append(
            dict(
                **pair_row(s.scenario, *s.ids),
                swings=s.plan.swings,
                flexes=s.plan.flexes,
                fallback=s.fallback,
                plan_clearance_m=round(s.clearance_m, 4),
                **result.to_json(),
            )
        )
        print(json.dumps(runs[-1]), flush=True, file=sys.stderr)
    return runs


def summary(runs: list[dict]) -> dict:
    def worst(key):
        return max((r[key] for r in runs if r[key] == r[key]), default=None)  # NaN-free max

    return {
        "runs": len(runs),
        "succeeded": sum(r["success"] for r in runs),
        "success_rate": sum(r["success"] for r in runs) / max(len(runs), 1),
        "swinging": sum(r["swings"] for r in runs),
        "flexing": sum(r["flexes"] for r in runs),
        "fallback": sum(r["fallback"] for r in runs),
        "tight_plans": sum(r["plan_clearance_m"] < TIGHT_CLEARANCE for r in runs),
        "failures": [r for r in runs if not r["success"]],
        "max_slip_m": worst("max_slip_m"),
        "object_pos_err_max_m": worst("object_pos_err_max_m"),
        "base_pos_err_max_m": worst("base_pos_err_max_m"),
        "sim_seconds": sum(r["sim_seconds"] for r in runs),
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--tight", type=int, default=40, help="pairs from the tight scenes")
    parser.add_argument("--shipped", type=int, default=20, help="pairs from the shipped training scenes")
    parser.add_argument("--seed", type=int, default=0)
    kind = parser.add_mutually_exclusive_group()
    kind.add_argument("--swinging", action="store_true")
    kind.add_argument("--radial", action="store_true", help="pairs only the radial refinement plans (planner.RADIAL)")
    parser.add_argument("--robots", type=int, choices=(2, 3), default=2, help="3: triples of the objects only three robots carry")
    parser.add_argument("--teams", type=int, default=30, help="with --robots 3: triples to run")
    args = parser.parse_args()
    start = time.perf_counter()
    # each half has its own generator, so a half runs the same pairs whatever the other's size
    only = Reason.OK_SWING if args.swinging else Reason.OK_RADIAL if args.radial else None
    config = RADIAL if args.radial else FAST
    if args.robots == 3:
        config = replace(FAST, team_swing=args.swinging)
        entries = TEAM_DOORS if args.swinging else TEAMS
        halves = {"teams": run_half(entries, args.teams, np.random.default_rng([args.seed, 3]), only, robots=3, config=config)}
    else:
        halves = {
            "tight": run_half(TIGHT, args.tight, np.random.default_rng([args.seed, 1]), only, config=config),
            # with --radial the second half ("dead_end") comes from common.RADIAL_SCENES, not the training scenes
            ("dead_end" if args.radial else "shipped"): run_half(
                RADIAL_SCENES if args.radial else TRAINING_SCENARIOS, args.shipped, np.random.default_rng(args.seed), only, config=config
            ),
        }
    out = {name: summary(runs) for name, runs in halves.items()}
    out["all"] = summary([run for runs in halves.values() for run in runs])
    out["wall_seconds"] = round(time.perf_counter() - start, 1)
    out["clearances_m"] = {"object": config.object_clearance, "base": config.base_clearance}
    out["runs_detail"] = halves
    out["provenance"] = provenance(config, swinging_only=args.swinging, radial_only=args.radial, seed=args.seed, robots=args.robots)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
