"""Completeness check: fast labels against the slow reference planner, on tight scenes and
on the shipped ones, reported separately.

The reference plans on a lattice of twice the resolution in x, y and yaw, without the
single-robot pruning (every pair is searched), with the same swing refinement and the same
clearances. Each half draws one random table and yaw for each of its (scene, object)
entries and samples pairs among those that need planning (different handles, bases not
overlapping at the grasp, grasps that can hold the object): an equal share per scenario,
topped up from the others where a scenario has too few (`sample_pairs`). Prints one JSON object with, per half, the agreement, the
disagreements both ways with their reasons, and how many pairs needed a swing; each
scenario's progress goes to stderr as it is done.
--clearances OBJECT BASE plans both with those clearances (m) instead of the configured ones;
--radial gives both the radial refinement (planner.RADIAL's modes) and adds a third half,
"dead_end" (common.RADIAL_SCENES), which --dead-end runs alone.
Run: .venv/bin/python benchmarks/reference_agreement.py [--pairs 150] [--seed 0] [--tight | --shipped | --dead-end]
         [--clearances OBJECT BASE] [--radial]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass, replace

import numpy as np

from cograsp_ms.candidates import Candidate, grasp_candidates
from cograsp_ms.planning.planner import FAST, RADIAL, REFERENCE, PlannerConfig, TransportPlanner
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario
from common import RADIAL_SCENES, SHIPPED, TIGHT, needs_planning, pair_row, provenance, random_scenario


@dataclass
class Draw:
    """One scenario of a half and the pairs sampled from it. Its planners are built when it
    is compared and dropped after: one planner of a tight scene holds gigabytes of masks."""

    scenario: Scenario
    candidates: list[Candidate]
    pairs: list[tuple[int, int]]


def sample_pairs(entries, n_pairs: int, rng: np.random.Generator, config: PlannerConfig = FAST) -> list[Draw]:
    """A random table and yaw for each (scene, object) entry and `n_pairs` pairs in all
    among those that need planning, shared out equally and topped up from the scenarios
    that have more."""
    draws = []
    for entry in entries:
        scenario = random_scenario(entry, rng)
        candidates = grasp_candidates(scenario)
        eligible = needs_planning(TransportPlanner(scenario, candidates, config))
        draws.append(Draw(scenario, candidates, [eligible[k] for k in rng.permutation(len(eligible))]))
    share = [0] * len(draws)
    while sum(share) < n_pairs and any(n < len(d.pairs) for n, d in zip(share, draws)):
        for k, d in enumerate(draws):
            if share[k] < len(d.pairs) and sum(share) < n_pairs:
                share[k] += 1
    for n, d in zip(share, draws):
        d.pairs = d.pairs[:n]
    return draws


def compare(draws: list[Draw], config: PlannerConfig = FAST, reference_config: PlannerConfig = REFERENCE) -> dict:
    """Fast against reference on every sampled pair, one scenario's planners at a time (the
    reference's lattices are 8x larger): `draws` is emptied as it goes."""
    rows, scenarios, start = [], [], time.perf_counter()
    while draws:
        d = draws.pop(0)
        scenarios.append([d.scenario.scene.name, d.scenario.obj.name, d.scenario.table, round(d.scenario.yaw, 4), len(d.pairs)])
        planner, first = TransportPlanner(d.scenario, d.candidates, config), len(rows)
        reference = TransportPlanner(d.scenario, d.candidates, reference_config)
        for i, j in d.pairs:
            fast, fast_reason = planner.plan(i, j)
            ref, ref_reason = reference.plan(i, j)
            rows.append(
                dict(
                    **pair_row(d.scenario, i, j),
                    fast=fast is not None,
                    reference=ref is not None,
                    fast_reason=fast_reason,
                    reference_reason=ref_reason,
                    fallback=planner.on_fine_lattice(i) or planner.on_fine_lattice(j),
                    fast_clearance_m=None if fast is None else round(fast.verify(d.scenario).min_clearance_m, 4),
                )
            )
        del planner, reference  # freed before the next scenario builds its own, not after
        print(
            json.dumps(
                dict(
                    scenario=scenarios[-1],
                    seconds=round(time.perf_counter() - start, 1),
                    disagreements=[r["pair"] for r in rows[first:] if r["fast"] != r["reference"]],
                )
            ),
            file=sys.stderr,
            flush=True,
        )
    fast_only = [r for r in rows if r["fast"] and not r["reference"]]
    ref_only = [r for r in rows if r["reference"] and not r["fast"]]
    return {
        "pairs": len(rows),
        "scenarios": scenarios,
        "agreement": 1 - (len(fast_only) + len(ref_only)) / max(len(rows), 1),
        "feasible_fast": sum(r["fast"] for r in rows),
        "feasible_reference": sum(r["reference"] for r in rows),
        "swing_fast": sum(r["fast_reason"] == Reason.OK_SWING for r in rows),
        "swing_reference": sum(r["reference_reason"] == Reason.OK_SWING for r in rows),
        "radial_fast": sum(r["fast_reason"] == Reason.OK_RADIAL for r in rows),
        "radial_reference": sum(r["reference_reason"] == Reason.OK_RADIAL for r in rows),
        "fast_only": fast_only,
        "reference_only": ref_only,
        "seconds": round(time.perf_counter() - start, 1),
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pairs", type=int, default=150, help="pairs per half")
    parser.add_argument("--seed", type=int, default=0)
    only = parser.add_mutually_exclusive_group()
    only.add_argument("--tight", action="store_true", help="the tight half only")
    only.add_argument("--shipped", action="store_true", help="the shipped half only")
    only.add_argument("--dead-end", action="store_true", help="with --radial: the dead_end half only")
    parser.add_argument("--clearances", type=float, nargs=2, metavar=("OBJECT", "BASE"), help="object and base clearance (m)")
    parser.add_argument("--radial", action="store_true", help="both planners with the radial refinement (planner.RADIAL's modes)")
    args = parser.parse_args()
    if args.dead_end and not args.radial:
        parser.error("--dead-end needs --radial")
    overrides = {} if args.clearances is None else dict(object_clearance=args.clearances[0], base_clearance=args.clearances[1])
    if args.radial:
        overrides["radial_m"] = RADIAL.radial_m
    fast, reference = replace(FAST, **overrides), replace(REFERENCE, **overrides)
    # each half has its own generator, so a half samples the same pairs whether or not the other runs
    halves = {"tight": (TIGHT, np.random.default_rng([args.seed, 1])), "shipped": (SHIPPED, np.random.default_rng(args.seed))}
    if args.radial:
        halves["dead_end"] = (RADIAL_SCENES, np.random.default_rng([args.seed, 2]))
    chosen = [name for name, flag in (("tight", args.tight), ("shipped", args.shipped), ("dead_end", args.dead_end)) if flag]
    if chosen:
        halves = {chosen[0]: halves[chosen[0]]}
    out = {name: compare(sample_pairs(entries, args.pairs, rng, fast), fast, reference) for name, (entries, rng) in halves.items()}
    out["provenance"] = provenance(fast, reference_config=asdict(reference), seed=args.seed, pairs_per_half=args.pairs)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
