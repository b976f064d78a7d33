"""The `cograsp` command line. Every subcommand takes --json and then prints exactly one
JSON object as its last stdout line."""

from __future__ import annotations

import argparse
import json
import sys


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
    demo = sub.add_parser("demo", help="one robot drives up, grasps a 0.6 kg box by its handle and lifts it; writes an mp4")
    demo.add_argument("--out", default="outputs/demo", help="folder for the video (default: outputs/demo)")
    demo.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    demo.set_defaults(handler=_demo)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    result = args.handler(args)
    if args.json:
        print(json.dumps(result))
    return 0 if result.get("success", True) else 1


if __name__ == "__main__":
    sys.exit(main())
