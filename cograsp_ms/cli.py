"""The `cograsp` command line. Every subcommand takes --json and then prints exactly one
JSON object as its last stdout line. Bad input (a spec file, an argument, an output path)
gets one error line naming it and exit code 2, before any work starts; Ctrl-C one line
and exit code 130."""

from __future__ import annotations

import argparse
import sys

from cograsp_ms.cli_args import (
    OneLineParser,
    add_radial_argument,
    add_team_swing_argument,
    add_video_arguments,
    finite_float,
    integer,
    planner_config,
)
from cograsp_ms.errors import InputError
from cograsp_ms.specs import SpecError
from cograsp_ms.writing import check_output, json_text


def _add_scenario_flags(parser: argparse.ArgumentParser, pair: bool = False) -> None:
    """Scenario flags; with `pair`, also the ordered candidate pair (I J) to plan or run, or
    a team of three (I J K) for three robots."""
    parser.add_argument("--scene", required=True, help="shipped scene name or path to a scene .json")
    parser.add_argument("--object", required=True, help="shipped object name or path to an object .json")
    parser.add_argument("--table", type=integer, default=0, help="index of the table the object starts on")
    yaw = parser.add_mutually_exclusive_group()
    yaw.add_argument("--yaw", type=integer, default=0, help="index into the scene's orientation grid over [-pi, pi)")
    yaw.add_argument("--yaw-rad", type=finite_float, default=None, help="object yaw in radians instead")
    if pair:
        team = parser.add_mutually_exclusive_group(required=True)
        team.add_argument("--pair", nargs=2, type=integer, metavar=("I", "J"), help="robot 0 takes candidate I, robot 1 candidate J")
        team.add_argument("--triple", nargs=3, type=integer, metavar=("I", "J", "K"), help="three robots: robot k takes the k-th candidate")


def _add_output(parser: argparse.ArgumentParser, flag: str, folder: bool = False, **kwargs) -> None:
    """An output path flag, recorded so `main` checks it can be written before any work."""
    parser.add_argument(flag, **kwargs)
    parser.set_defaults(outputs=(*(parser.get_default("outputs") or ()), (flag, folder)))


def _check_outputs(args) -> None:
    for flag, folder in getattr(args, "outputs", ()):
        path = getattr(args, flag.lstrip("-").replace("-", "_"))
        if path is not None:
            check_output(path, flag, folder)


def _scenario(args):
    from cograsp_ms.scenario import Scenario

    return Scenario.load(args.scene, args.object, args.table, yaw_index=args.yaw, yaw_rad=args.yaw_rad, flags=True)


def _scenario_and_team(args):
    """(scenario, candidates, ids): --pair (or --triple) checked against the candidates
    (cheap to find) before any planning or physics starts; `plan` and `execute` share this."""
    from cograsp_ms.candidates import grasp_candidates

    scenario = _scenario(args)
    candidates = grasp_candidates(scenario)
    m = len(candidates)
    flag, ids = ("--pair", args.pair) if args.pair is not None else ("--triple", args.triple)
    for index in ids:
        if not 0 <= index < m:
            why = "the scenario has no grasp candidates" if m == 0 else f"the scenario has {m} grasp candidates"
            raise SpecError(f"{flag}: candidate index {index} out of range 0..{m - 1} ({why})")
    return scenario, candidates, tuple(ids)


def _team_name(ids) -> str:
    """ "pair (0, 7)" or "triple (1, 18, 48)"."""
    return f"{'pair' if len(ids) == 2 else 'triple'} ({', '.join(map(str, ids))})"


def _progress(args, total: int, desc: str, unit: str):
    """(callback(done), close) driving a progress bar on an interactive terminal, or no-ops."""
    if args.json or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit=unit)
    return (lambda done: bar.update(done - bar.n)), bar.close


def _show(args) -> dict:
    from cograsp_ms.show import write_show

    out = write_show(_scenario(args), args.out)
    if not args.json:
        print(f"wrote {out}")
    return {"out": out}


def _candidates(args) -> dict:
    import time

    from cograsp_ms.candidates import grasp_candidates

    start = time.perf_counter()
    scenario = _scenario(args)
    progress, close = _progress(args, len(scenario.obj.handles), "candidates", "handle")
    found = grasp_candidates(scenario, progress)
    close()
    seconds = time.perf_counter() - start
    if args.plot:
        import matplotlib.pyplot as plt

        from cograsp_ms.plan_view import draw_candidates, draw_scenario, save_figure

        fig, ax = plt.subplots(figsize=(8, 7))
        draw_scenario(ax, scenario)
        draw_candidates(ax, found)
        save_figure(fig, args.plot)
    if not args.json:
        if found:
            print(f"{len(found)} grasp candidates in {seconds:.2f} s")
        else:
            print("no grasp candidate: around every handle the base collides, the gripper's way in is blocked or the arm cannot reach")
    return {"m": len(found), "candidates": [c.as_list() for c in found], "seconds": seconds}


def _label(args) -> dict:
    from cograsp_ms.oracle import FeasibilityOracle
    from cograsp_ms.reasons import Reason
    from cograsp_ms.writing import write_json_atomic

    oracle = FeasibilityOracle(_scenario(args), planner_config(args.radial))
    m = len(oracle.candidates)
    progress, close = _progress(args, m, "labelling", "centre")
    labels = oracle.label_all(progress=(lambda i: progress(i + 1)) if progress else None)
    close()
    pairs = m * (m - 1)
    feasible = int(labels.S.sum())
    swinging = 2 * labels.reasons.get(Reason.OK_SWING, 0)
    radial = 2 * labels.reasons.get(Reason.OK_RADIAL, 0)
    if args.labels_out:
        write_json_atomic(args.labels_out, labels.to_json())
    if not args.json:
        if m == 0:
            print("no feasible pair: the scenario has no grasp candidates")
        elif feasible == 0:
            print(f"no feasible pair: none of the {pairs} ordered pairs of {m} candidates can carry the object to the goal")
        else:
            print(
                f"{feasible} of {pairs} ordered pairs feasible ({m} candidates; {swinging} need a base to swing "
                f"about its handle" + (f", {radial} to move along its arm" if args.radial else "") + f"), {labels.seconds:.1f} s"
            )
    return {
        "m": m,
        "pairs": pairs,
        "feasible": feasible,
        "swinging": swinging,
        "radial": radial,
        "seconds": labels.seconds,
        "ms_per_pair": 1000 * labels.seconds / pairs if pairs else None,
    }


def _plan(args) -> dict:
    scenario, candidates, ids = _scenario_and_team(args)
    from cograsp_ms.oracle import FeasibilityOracle
    from cograsp_ms.planning.trajectory import timed

    oracle = FeasibilityOracle(scenario, planner_config(args.radial, args.team_swing), candidates)
    plan, reason = oracle.plan(*ids)
    if plan is None:
        if not args.json:
            print(f"{_team_name(ids)} is infeasible: {reason}{_team_hint(scenario, ids)}")
        return {"feasible": False, "reason": reason, "duration_s": None, "segments": 0, "min_clearance_m": None, "swings": False, "flexes": False}
    check = plan.verify(scenario)
    reason = reason if check.ok else check.reason  # the planner's ok / ok_swing / ok_radial, as `label` counts it
    trajectory = timed(plan)
    if args.trajectory_out:
        trajectory.write(args.trajectory_out)
    if args.plot:
        import matplotlib.pyplot as plt

        from cograsp_ms.plan_view import draw_candidates, draw_scenario, draw_swept, save_figure

        fig, ax = plt.subplots(figsize=(8, 7))
        draw_scenario(ax, scenario, robot_poses=[candidates[k].base_pose for k in ids])
        draw_candidates(ax, candidates, highlight=ids)
        draw_swept(ax, scenario, trajectory)
        save_figure(fig, args.plot)
    if not args.json:
        how = "a base swings about its handle" if plan.swings else "a base moves along its arm"
        formation = f"flexible ({how})" if plan.flexes else "rigid"
        print(
            f"{_team_name(ids)} {reason}: {trajectory.duration:.1f} s, {plan.path.segments} Bezier segments, clearance "
            f"{check.min_clearance_m * 100:.1f} cm, {formation} formation"
        )
    return {
        "feasible": bool(check.ok),
        "reason": reason,
        "duration_s": trajectory.duration,
        "segments": plan.path.segments,
        "min_clearance_m": check.min_clearance_m,
        "swings": plan.swings,
        "flexes": plan.flexes,
    }


def _execute(args) -> dict:
    scenario, candidates, ids = _scenario_and_team(args)
    from cograsp_ms.execution import execute_team
    from cograsp_ms.oracle import FeasibilityOracle

    oracle = FeasibilityOracle(scenario, planner_config(args.radial, args.team_swing), candidates)
    result, video = execute_team(scenario, ids, video_dir=args.video, oracle=oracle, video_size=args.video_size, video_fps=args.video_fps)
    if not args.json:
        print(_execution_line(ids, result, video) + (_team_hint(scenario, ids) if result.plan_reason is not None else ""))
    return {**result.to_json(), "video": video}


def _team_hint(scenario, ids) -> str:
    """Where the object needs more robots than were given, say so (its every pair fails the statics)."""
    needed = scenario.obj.robots_needed
    return f" ({scenario.obj.name}, {scenario.obj.mass:g} kg, needs {needed} robots: give --triple)" if len(ids) < needed else ""


def _execution_line(ids, result, video) -> str:
    """What a run measured, or, where nothing ran, why the planner found no plan."""
    if result.plan_reason is not None:
        return f"{_team_name(ids)}: {result.reason} ({result.plan_reason})"
    return (
        f"{_team_name(ids)}: {result.reason}; slip {result.max_slip_m * 1000:.1f} mm, reach "
        f"{result.reach_min_m:.3f}-{result.reach_max_m:.3f} m, goal error {result.final_pos_err_m:.3f} m" + (f"; video {video}" if video else "")
    )


def _demo(args) -> dict:
    from cograsp_ms.demo import run_demo

    summary = run_demo(args.out, args.video_size, args.video_fps)
    if not args.json:
        print(f"{summary['scenario']}: pair {summary['pair']} -> {summary['reason']}")
        print(f"video: {summary['video']}")
    return summary


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="cograsp", description=__doc__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    show = sub.add_parser("show", help="overview picture and map-camera image of a scenario")
    _add_scenario_flags(show)
    _add_output(show, "--out", required=True, help="PNG to write")
    show.set_defaults(handler=_show)

    cands = sub.add_parser("candidates", help="grasp candidates of a scenario (paper, Appendix A)")
    _add_scenario_flags(cands)
    _add_output(cands, "--plot", help="PNG with the scene and the candidate base positions")
    cands.set_defaults(handler=_candidates)

    label = sub.add_parser("label", help="feasibility of all ordered candidate pairs")
    _add_scenario_flags(label)
    _add_output(label, "--labels-out", help='JSON {"candidates": [...], "S": [[...]]}')
    add_radial_argument(label)
    label.set_defaults(handler=_label)

    plan = sub.add_parser("plan", help="transport trajectory for one ordered pair (or triple) of candidates")
    _add_scenario_flags(plan, pair=True)
    _add_output(plan, "--plot", help="PNG with the swept footprints")
    _add_output(plan, "--trajectory-out", help="JSON trajectory sampled at 50 Hz")
    add_radial_argument(plan)
    add_team_swing_argument(plan)
    plan.set_defaults(handler=_plan)

    execute = sub.add_parser("execute", help="full-physics run of one planned pair (or triple)")
    _add_scenario_flags(execute, pair=True)
    _add_output(execute, "--video", folder=True, help="folder for the mp4 (overview camera)")
    add_video_arguments(execute)
    add_radial_argument(execute)
    add_team_swing_argument(execute)
    execute.set_defaults(handler=_execute)

    demo = sub.add_parser("demo", help="two robots carry a bar through the lab's 65 cm passage in full physics; writes video + summary")
    _add_output(demo, "--out", folder=True, default="outputs/demo", help="folder for the video and summary.json (default: outputs/demo)")
    add_video_arguments(demo)
    demo.set_defaults(handler=_demo)

    from cograsp_ms import results_cli
    from cograsp_ms.ce import cli as ce_cli
    from cograsp_ms.dataset import cli as dataset_cli
    from cograsp_ms.demos import cli as demos_cli
    from cograsp_ms.evaluation import cli as evaluation_cli
    from cograsp_ms.procedural import cli as procedural_cli

    dataset_cli.add_parsers(sub, _add_output)
    ce_cli.add_parsers(sub, _add_output)
    evaluation_cli.add_parsers(sub, _add_output)
    demos_cli.add_parsers(sub, _add_output)
    results_cli.add_parsers(sub, _add_output)
    procedural_cli.add_parsers(sub, _add_output)

    for command in sub.choices.values():
        command.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    return parser


def main(argv=None) -> int:
    from cograsp_ms import interrupts

    interrupts.install()
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        _check_outputs(args)
        result = args.handler(args)
    except InputError as err:
        print(f"cograsp {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cograsp {args.command}: interrupted", file=sys.stderr)
        return 130
    if args.json:
        print(json_text(result))
    return 0 if result.get("success", True) else 1


if __name__ == "__main__":
    sys.exit(main())
