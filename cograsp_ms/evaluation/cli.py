"""`cograsp evaluate` (parser and handler; cograsp_ms/cli.py adds it beside the others)."""

from __future__ import annotations

import os
from pathlib import Path

from cograsp_ms.cli_args import (
    add_radial_argument,
    add_ray_argument,
    add_team_swing_argument,
    add_video_arguments,
    positive_float,
    positive_int,
    seed,
)
from cograsp_ms.policies.pair_policies import MODEL_POLICIES
from cograsp_ms.progress import terminal_progress, tqdm_bar
from cograsp_ms.stats import format_rate


def add_parsers(sub, add_output) -> None:
    p = sub.add_parser("evaluate", help="task evaluation in full physics: a policy's pairs planned and executed until one carries the object")
    p.add_argument("--split", required=True, help="shipped split name (generalization, train, lab, smoke, ...) or a split .json")
    p.add_argument(
        "--policy",
        default="ce",
        help=(
            "ce (default), ce_screened (the CE ranking less the pairs the planner's screens rule out), "
            "random, brute_force, oracle, or MODULE:CLASS (your own, see README)"
        ),
    )
    p.add_argument(
        "--model", default=None, help="CE checkpoint for the ce policy (default: the bundled one, assets/models/ce_twin-free_radial_128.pt)"
    )
    p.add_argument(
        "--baselines",
        nargs="*",
        default=["random"],
        metavar="POLICY",
        help="policies evaluated beside it under the same protocol (default: random; e.g. random brute_force)",
    )
    p.add_argument("--k", nargs="+", type=positive_int, default=[1, 3, 5], help="success@k reported for these k; max(k) pairs are tried")
    p.add_argument("--limit", type=positive_int, default=None, help="only the first N scenarios of the split")
    p.add_argument(
        "--workers", type=positive_int, default=None, help="scenarios evaluated in parallel processes (default 1; with --ray alone: the core count)"
    )
    add_ray_argument(p)
    p.add_argument("--seed", type=seed, default=0, help="seed of the random policy's draws (per scenario)")
    p.add_argument("--max-plans", type=positive_int, default=2000, help="pairs brute force may plan per scenario before it gives up")
    p.add_argument(
        "--policy-timeout",
        type=positive_float,
        default=60.0,
        metavar="SECONDS",
        help="a MODULE:CLASS policy taking longer per scenario is stopped, recorded as policy_error (default 60)",
    )
    add_radial_argument(p)
    add_include_seen(p)
    add_output(p, "--out", folder=True, default=None, help="folder for episodes.jsonl, report.md and figures (default: outputs/evaluate/SPLIT)")
    add_output(p, "--videos", folder=True, default=None, help="film the evaluated policy's executions into this folder")
    p.add_argument("--video-episodes", type=positive_int, default=3, help="film the first N scenarios (default 3)")
    p.add_argument("--video-failures", action="store_true", help="film every scenario, keep only failed executions")
    add_video_arguments(p)
    p.set_defaults(handler=_evaluate)

    t = sub.add_parser("evaluate-teams", help="three-robot scenarios: the CE model's triples against random, offline and (--physics) in full physics")
    t.add_argument("--split", required=True, help="a split of three-robot scenarios (shipped: teams) or a split .json")
    t.add_argument("--model", default=None, help="CE checkpoint (default: the bundled one; a two-robot checkpoint ranks triples unchanged)")
    t.add_argument("--k", nargs="+", type=positive_int, default=[1, 3, 5], help="top-k and success@k reported for these k")
    t.add_argument("--limit", type=positive_int, default=None, help="only the first N scenarios of the split")
    t.add_argument("--seed", type=seed, default=0, help="seed of the random order (per scenario)")
    t.add_argument("--physics", action="store_true", help="also execute each policy's triples in full physics until one carries the object")
    t.add_argument(
        "--workers", type=positive_int, default=None, help="scenarios evaluated in parallel processes (default 1; with --ray alone: the core count)"
    )
    add_team_swing_argument(t)
    add_ray_argument(t)
    add_include_seen(t)
    add_output(t, "--out", folder=True, default=None, help="folder for episodes.jsonl and summary.json (default: outputs/evaluate-teams/SPLIT)")
    add_output(t, "--labels", folder=True, default=None, help="folder the triple labels are kept in and reused from (default: OUT/labels)")
    t.set_defaults(handler=_evaluate_teams)


def add_include_seen(parser) -> None:
    parser.add_argument(
        "--include-seen", action="store_true", help="evaluate even scenarios the model learnt from (or a twin or yaw neighbour of): not held out"
    )


def held_out_check(split, limit: int | None, model: str, include_seen: bool) -> int | None:
    """How many of the evaluated scenarios the model saw (None: it records nothing); any is
    refused unless `include_seen` (ce/seen.py)."""
    from cograsp_ms.ce.seen import refuse_seen, seen_in, warn_unrecorded
    from cograsp_ms.dataset.identity import split_identities

    scenarios = split_identities(split)[:limit]
    count = seen_in(model, scenarios)
    refuse_seen(count, len(scenarios), f"--split {split.name}", model, include_seen)
    if count is None:
        warn_unrecorded(model)
    return count


def _evaluate(args) -> dict:
    from cograsp_ms.dataset.splits import load_split
    from cograsp_ms.evaluation.report import summarise, write_report
    from cograsp_ms.evaluation.run import EvaluationSettings, evaluate, policy_name
    from cograsp_ms.policies.pair_policies import BUNDLED_MODEL, load_policy
    from cograsp_ms.ray_jobs import address_of
    from cograsp_ms.writing import check_output

    split = load_split(args.split)
    out = args.out or str(Path("outputs/evaluate") / split.name)
    check_output(out, "--out", folder=True)
    load_policy(args.policy, args.model)
    for spec in args.baselines:
        load_policy(spec, args.model, flag="--baselines")
    ray_address = address_of(args.ray)
    workers = args.workers or ((os.cpu_count() or 1) if args.ray == "local" else 1)
    policies = tuple(dict.fromkeys([args.policy, *args.baselines]))
    settings = EvaluationSettings(
        policies=policies,
        model=str(args.model or BUNDLED_MODEL),
        ks=tuple(sorted(set(args.k))),
        seed=args.seed,
        max_plans=args.max_plans,
        videos=args.videos,
        video_episodes=args.video_episodes,
        video_failures=args.video_failures,
        video_size=args.video_size,
        video_fps=args.video_fps,
        policy_timeout=args.policy_timeout,
        radial=args.radial,
    )
    names = [policy_name(spec) for spec in policies]
    model = settings.model if set(names) & set(MODEL_POLICIES) else None
    seen = None if model is None else held_out_check(split, args.limit, model, args.include_seen)
    with terminal_progress(args.json, lambda: tqdm_bar(f"evaluate {split.name}")) as bar:
        run = evaluate(split, out, settings, args.limit, workers, bar, use_ray=args.ray is not None, ray_address=ray_address)
    summary = summarise(run["episodes"], names, list(settings.ks))
    report = write_report(out, summary, run["episodes"], f"{split.name}, policy {names[0]}")
    if not args.json:
        for name in names:
            rates = summary["policies"][name]
            print(f"{name:>12}: " + "  ".join(f"success@{k} {format_rate(rates['intervals'][f'top{k}'])}" for k in settings.ks))
        print(f"{summary['episodes']} scenarios, {run['seconds']:.0f} s; report {report}")
    return {**summary, "model": model, "seen_scenarios": seen, "out": out, "report": report, "seconds": run["seconds"]}


def _evaluate_teams(args) -> dict:
    from cograsp_ms.dataset.splits import load_split
    from cograsp_ms.evaluation.teams import TeamSettings, evaluate_teams
    from cograsp_ms.policies.pair_policies import BUNDLED_MODEL, load_policy
    from cograsp_ms.ray_jobs import address_of
    from cograsp_ms.writing import check_output, write_json_atomic

    split = load_split(args.split)
    out = args.out or str(Path("outputs/evaluate-teams") / split.name)
    check_output(out, "--out", folder=True)
    load_policy("ce", args.model)  # a bad checkpoint fails here, before any work
    settings = TeamSettings(
        model=str(args.model or BUNDLED_MODEL), ks=tuple(sorted(set(args.k))), seed=args.seed, physics=args.physics, team_swing=args.team_swing
    )
    seen = held_out_check(split, args.limit, settings.model, args.include_seen)
    ray_address = address_of(args.ray)
    workers = args.workers or ((os.cpu_count() or 1) if args.ray == "local" else 1)
    with terminal_progress(args.json, lambda: tqdm_bar(f"evaluate-teams {split.name}")) as bar:
        progress = None if bar is None else (lambda done: bar.update(done - bar.n))
        summary = evaluate_teams(split, out, settings, args.limit, progress, args.labels, workers, args.ray is not None, ray_address)
    write_json_atomic(Path(out) / "summary.json", summary)
    if not args.json:
        for policy in ("ce", "ce_screened", "random"):
            kinds = ["top"] + (["success@"] if args.physics else [])
            print(f"{policy:>11}: " + "  ".join(f"{kind}{k} {format_rate(summary[policy][f'{kind}{k}'])}" for kind in kinds for k in settings.ks))
        for name, over in (("random_expected", "all"), ("random_screened_expected", "screened")):
            print(f"random's exact expectation over {over} triples: " + "  ".join(f"{k} {100 * v:.1f} %" for k, v in summary[name].items()))
        print(f"{summary['with_feasible_triple']} of {summary['scenarios']} scenarios with a feasible triple; {out}")
    return {**summary, "seen_scenarios": seen, "out": out}
