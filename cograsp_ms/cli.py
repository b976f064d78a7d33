"""The `cograsp` command line. Every subcommand takes --json and then prints exactly one
JSON object as its last stdout line. Bad input gets one error line and exit code 2."""

from __future__ import annotations

import argparse
import json
import sys

from cograsp_ms.specs import SpecError


def _add_scenario_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", required=True, help="shipped scene name or path to a scene .json")
    parser.add_argument("--object", required=True, help="shipped object name or path to an object .json")
    parser.add_argument("--table", type=int, default=0, help="index of the table the object starts on")
    yaw = parser.add_mutually_exclusive_group()
    yaw.add_argument("--yaw", type=int, default=0, help="index into the scene's orientation grid over [-pi, pi)")
    yaw.add_argument("--yaw-rad", type=float, default=None, help="object yaw in radians instead")


def _scenario(args):
    from cograsp_ms.scenario import Scenario

    return Scenario.load(args.scene, args.object, args.table, yaw_index=args.yaw, yaw_rad=args.yaw_rad)


def _show(args) -> dict:
    from cograsp_ms.show import write_show

    out = write_show(_scenario(args), args.out)
    if not args.json:
        print(f"wrote {out}")
    return {"out": out}


def _demo(args) -> dict:
    from cograsp_ms.lift_demo import run_handle_lift

    result = run_handle_lift(video_dir=args.out)
    if not args.json:
        state = "held" if result.success else "FAILED"
        print(f"grasp {state}: box lifted {result.lift_m * 100:.1f} cm, handle slip {result.max_slip_m * 1000:.1f} mm")
        print(f"video: {result.video}")
    return result.to_json()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cograsp", description=__doc__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    show = sub.add_parser("show", help="overview picture and map-camera image of a scenario")
    _add_scenario_flags(show)
    show.add_argument("--out", required=True, help="PNG to write")
    show.set_defaults(handler=_show)

    demo = sub.add_parser("demo", help="one robot drives up, grasps a 0.6 kg box by its handle and lifts it; writes an mp4")
    demo.add_argument("--out", default="outputs/demo", help="folder for the video (default: outputs/demo)")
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
