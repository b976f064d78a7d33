"""The `cograsp` command line. Every subcommand takes --json and then prints exactly one
JSON object as its last stdout line. Bad input gets one error line and exit code 2."""

from __future__ import annotations

import argparse
import json
import sys

from cograsp_ms.specs import SpecError


def _add_scenario_flags(parser: argparse.ArgumentParser, pair: bool = False) -> None:
    """Scenario flags; with `pair`, also the ordered candidate pair (I J) to plan or run."""
    parser.add_argument("--scene", required=True, help="shipped scene name or path to a scene .json")
    parser.add_argument("--object", required=True, help="shipped object name or path to an object .json")
    parser.add_argument("--table", type=int, default=0, help="index of the table the object starts on")
    yaw = parser.add_mutually_exclusive_group()
    yaw.add_argument("--yaw", type=int, default=0, help="index into the scene's orientation grid over [-pi, pi)")
    yaw.add_argument("--yaw-rad", type=float, default=None, help="object yaw in radians instead")
    if pair:
        parser.add_argument("--pair", nargs=2, type=int, required=True, metavar=("I", "J"))


def _scenario(args):
    from cograsp_ms.scenario import Scenario

    return Scenario.load(args.scene, args.object, args.table, yaw_index=args.yaw, yaw_rad=args.yaw_rad)


def _show(args) -> dict:
    from cograsp_ms.show import write_show

    out = write_show(_scenario(args), args.out)
    if not args.json:
        print(f"wrote {out}")
    return {"out": out}


def _candidates(args) -> dict:
    import time

    from cograsp_ms.candidates import require_candidates

    start = time.perf_counter()
    scenario = _scenario(args)
    found = require_candidates(scenario)
    seconds = time.perf_counter() - start
    if args.plot:
        import matplotlib.pyplot as plt

        from cograsp_ms.plan_view import draw_candidates, draw_scenario, save_figure

        fig, ax = plt.subplots(figsize=(8, 7))
        draw_scenario(ax, scenario)
        draw_candidates(ax, found)
        save_figure(fig, args.plot)
    if not args.json:
        print(f"{len(found)} grasp candidates in {seconds:.2f} s")
    return {"m": len(found), "candidates": [c.as_list() for c in found], "seconds": seconds}


def _label(args) -> dict:
    from cograsp_ms.oracle import FeasibilityOracle
    from cograsp_ms.writing import write_json_atomic

    oracle = FeasibilityOracle(_scenario(args))
    m = len(oracle.candidates)
    bar = None
    if not args.json and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=m, desc="labelling", unit="centre")
    labels = oracle.label_all(progress=(lambda _: bar.update(1)) if bar else None)
    if bar:
        bar.close()
    pairs = m * (m - 1)
    feasible = int(labels.S.sum())
    swinging = 2 * labels.reasons.get("ok_swing", 0)
    if args.labels_out:
        write_json_atomic(args.labels_out, labels.to_json())
    if not args.json:
        if feasible == 0:
            print(f"no feasible pair: none of the {pairs} ordered pairs of {m} candidates can carry the object to the goal")
        else:
            print(f"{feasible} of {pairs} ordered pairs feasible ({m} candidates; {swinging} need a base to swing "
                  f"about its handle), {labels.seconds:.1f} s")  # fmt: skip
    return {"m": m, "pairs": pairs, "feasible": feasible, "swinging": swinging, "seconds": labels.seconds,
            "ms_per_pair": 1000 * labels.seconds / max(pairs, 1)}  # fmt: skip


def _plan(args) -> dict:
    from cograsp_ms.oracle import FeasibilityOracle
    from cograsp_ms.planning.trajectory import timed

    oracle = FeasibilityOracle(_scenario(args))
    i, j = args.pair
    m = len(oracle.candidates)
    if not (0 <= i < m and 0 <= j < m):
        raise SpecError(f"--pair: candidate indices must be in 0..{m - 1}, got {i} {j}")
    plan, reason = oracle.plan(i, j)
    if plan is None:
        if not args.json:
            print(f"pair ({i}, {j}) is infeasible: {reason}")
        return {"feasible": False, "reason": reason, "duration_s": None, "segments": 0, "min_clearance_m": None, "swings": False}
    check = plan.verify(oracle.scenario)
    trajectory = timed(plan)
    if args.trajectory_out:
        trajectory.write(args.trajectory_out)
    if args.plot:
        import matplotlib.pyplot as plt

        from cograsp_ms.plan_view import draw_candidates, draw_scenario, draw_swept, save_figure

        fig, ax = plt.subplots(figsize=(8, 7))
        draw_scenario(ax, oracle.scenario, robot_poses=[oracle.candidates[k].base_pose for k in (i, j)])
        draw_candidates(ax, oracle.candidates, highlight=(i, j))
        draw_swept(ax, oracle.scenario, trajectory)
        save_figure(fig, args.plot)
    if not args.json:
        formation = "flexible (a base swings about its handle)" if plan.swings else "rigid"
        print(f"pair ({i}, {j}): {trajectory.duration:.1f} s, {plan.path.segments} Bezier segments, clearance "
              f"{check.min_clearance_m * 100:.1f} cm, {formation} formation")  # fmt: skip
    return {"feasible": bool(check.ok), "reason": check.reason, "duration_s": trajectory.duration,
            "segments": plan.path.segments, "min_clearance_m": check.min_clearance_m, "swings": plan.swings}  # fmt: skip


def _execute(args) -> dict:
    from cograsp_ms.execution import execute_pair

    i, j = args.pair
    result, video = execute_pair(_scenario(args), i, j, video_dir=args.video)
    if not args.json:
        print(f"pair ({i}, {j}): {result.reason}; slip {result.max_slip_m * 1000:.1f} mm, reach "
              f"{result.reach_min_m:.3f}-{result.reach_max_m:.3f} m, goal error {result.final_pos_err_m:.3f} m"
              + (f"; video {video}" if video else ""))  # fmt: skip
    return {**result.to_json(), "video": video}


def _demo(args) -> dict:
    from cograsp_ms.demo import run_demo

    summary = run_demo(args.out)
    if not args.json:
        print(f"{summary['scenario']}: pair {summary['pair']} -> {summary['reason']}")
        print(f"video: {summary['video']}")
    return summary


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cograsp", description=__doc__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    show = sub.add_parser("show", help="overview picture and map-camera image of a scenario")
    _add_scenario_flags(show)
    show.add_argument("--out", required=True, help="PNG to write")
    show.set_defaults(handler=_show)

    cands = sub.add_parser("candidates", help="grasp candidates of a scenario (paper, Appendix A)")
    _add_scenario_flags(cands)
    cands.add_argument("--plot", help="PNG with the scene and the candidate base positions")
    cands.set_defaults(handler=_candidates)

    label = sub.add_parser("label", help="feasibility of all ordered candidate pairs")
    _add_scenario_flags(label)
    label.add_argument("--labels-out", help='JSON {"candidates": [...], "S": [[...]]}')
    label.set_defaults(handler=_label)

    plan = sub.add_parser("plan", help="transport trajectory for one ordered pair of candidates")
    _add_scenario_flags(plan, pair=True)
    plan.add_argument("--plot", help="PNG with the swept footprints")
    plan.add_argument("--trajectory-out", help="JSON trajectory sampled at 50 Hz")
    plan.set_defaults(handler=_plan)

    execute = sub.add_parser("execute", help="full-physics run of one planned pair")
    _add_scenario_flags(execute, pair=True)
    execute.add_argument("--video", help="folder for the mp4 (overview camera)")
    execute.set_defaults(handler=_execute)

    demo = sub.add_parser("demo", help="two robots carry a bar through the lab's 65 cm passage in full physics; writes video + summary")
    demo.add_argument("--out", default="outputs/demo", help="folder for the video and summary.json (default: outputs/demo)")
    demo.set_defaults(handler=_demo)

    for command in sub.choices.values():
        command.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        result = args.handler(args)
    except SpecError as err:
        print(f"cograsp {args.command}: error: {err}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result))
    return 0 if result.get("success", True) else 1


if __name__ == "__main__":
    sys.exit(main())
