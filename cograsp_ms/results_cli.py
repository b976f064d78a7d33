"""`cograsp record-result` and `cograsp render-results` (results.py; cograsp_ms/cli.py adds
them beside the others)."""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path


def add_parsers(sub, add_output) -> None:
    p = sub.add_parser("record-result", help="run a command with --json and keep its output as docs/results/NAME.json")
    p.add_argument("name", metavar="NAME", help="record name (file docs/results/NAME.json)")
    p.add_argument("--title", required=True, help="what the record measures, as the results table names it")
    p.add_argument("--compare", default=None, metavar="TABLE", help="the table of docs/results/paper.json it stands beside")
    p.add_argument("--folder", default="docs/results", help="records folder (default docs/results)")
    p.add_argument(
        "--run",
        nargs=argparse.REMAINDER,
        required=True,
        metavar="COMMAND",
        help="the rest of the line: the command, e.g. cograsp evaluate-model ... --json",
    )
    p.set_defaults(handler=_record)

    p = sub.add_parser("render-results", help="docs/RESULTS.md and the README's results table from docs/results/*.json")
    p.add_argument("--check", action="store_true", help="only check that both match the records (exit 2 if not)")
    p.set_defaults(handler=_render)


def _executable(command: list[str]) -> list[str]:
    """`cograsp ...` runs this installation's console script even where it is not on PATH."""
    if command and command[0] == "cograsp" and shutil.which("cograsp") is None:
        return [sys.executable, "-c", "import cograsp_console, sys; sys.exit(cograsp_console.main())", *command[1:]]
    return command


def _record(args) -> dict:
    from cograsp_ms import results

    command = args.run
    entry = results.record(args.name, args.title, args.compare, command, Path(args.folder), runner=_executable)
    if not args.json:
        print(f"{args.folder}/{args.name}.json: {entry['kind']} record of `{entry['command']}`")
    return {"record": f"{args.folder}/{args.name}.json", "kind": entry["kind"]}


def _render(args) -> dict:
    from cograsp_ms import results

    summary = results.render(check=args.check)
    if not args.json:
        print(f"{summary['records']} records; " + (f"written: {', '.join(summary['written'])}" if summary["written"] else "up to date"))
    return summary
