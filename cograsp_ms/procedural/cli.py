"""`cograsp procedural` (parser and handler; cograsp_ms/cli.py adds it beside the others)."""

from __future__ import annotations

import argparse

from cograsp_ms.cli_args import bounded_int, positive_int, seed
from cograsp_ms.procedural.floor_plans import FAMILIES
from cograsp_ms.procedural.objects import SHAPES
from cograsp_ms.progress import terminal_progress, tqdm_bar

MAX_COUNT = 10_000
"""Most scenes or objects one call writes."""


def _names(known: tuple[str, ...], flag: str):
    """A parser of a comma-separated list of names from `known`."""

    def parse(text: str) -> tuple[str, ...]:
        names = tuple(n for n in text.split(",") if n)
        unknown = [n for n in names if n not in known]
        if unknown or not names:
            raise argparse.ArgumentTypeError(f"expected a comma-separated list of {', '.join(known)}, got {text!r}")
        return names

    parse.__name__ = flag
    return parse


def add_parsers(sub, add_output) -> None:
    p = sub.add_parser("procedural", help="seeded procedural scenes and objects written as spec files, with a split over them")
    p.add_argument("--scenes", type=bounded_int(MAX_COUNT, "a scene count"), required=True, help="floor plans to write")
    p.add_argument("--objects", type=bounded_int(MAX_COUNT, "an object count"), required=True, help="objects to write")
    p.add_argument("--seed", type=seed, default=0, help="seed of every draw (default 0): the same seed writes the same files")
    p.add_argument(
        "--families",
        type=_names(FAMILIES, "families"),
        default=FAMILIES,
        help=f"floor plan families, comma-separated (default: {','.join(FAMILIES)})",
    )
    p.add_argument("--shapes", type=_names(SHAPES, "shapes"), default=SHAPES, help=f"object outlines, comma-separated (default: {','.join(SHAPES)})")
    p.add_argument("--yaws", type=positive_int, default=4, help="yaws per scene, object and table, spread over the 24-yaw grid (default 4)")
    p.add_argument("--check-object", default="long_bar", help="object every scene must be traversable with, by the planner (default long_bar)")
    add_output(p, "--out", folder=True, required=True, help="new or empty folder for scenes/, objects/ and split.json")
    p.set_defaults(handler=_procedural)


def _procedural(args) -> dict:
    from cograsp_ms.procedural.write import Generation, write_procedural
    from cograsp_ms.specs import load_object

    load_object(args.check_object)  # a bad name fails in one line before any drawing
    gen = Generation(args.scenes, args.objects, args.seed, args.families, args.shapes, args.yaws, args.check_object)
    with terminal_progress(args.json, lambda: tqdm_bar("procedural", unit="scene")) as bar:
        summary = write_procedural(gen, args.out, bar)
    if not args.json:
        print(f"{summary['split']}: {summary['scenarios']} scenarios; split sha256 {summary['split_sha256'][:16]}")
    return summary
