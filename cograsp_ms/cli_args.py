"""Argument types and the parser of `cograsp`: every refusal is one line naming the flag.

argparse prints its usage before an error (4-7 lines) and words type errors after the
function's name ("invalid _positive value"); here a bad argument reads
`cograsp generate: --limit: expected a positive integer, got '-1'` and exits with 2.
"""

from __future__ import annotations

import argparse
import math
import sys

SEED_MAX = 2**32 - 1
"""numpy's legacy seeding and ManiSkill's reset seeds take 32-bit seeds."""


class OneLineParser(argparse.ArgumentParser):
    def error(self, message: str):
        message = message[len("argument ") :] if message.startswith("argument ") else message
        sys.stderr.write(f"{self.prog}: {' '.join(message.split())}\n")
        sys.exit(2)


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def integer(text: str) -> int:
    return _integer(text)


def positive_int(text: str) -> int:
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def non_negative_int(text: str) -> int:
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def seed(text: str) -> int:
    value = _integer(text)
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"expected a seed in 0..{SEED_MAX}, got {text!r}")
    return value


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def bounded_int(maximum: int, what: str):
    """A positive integer at most `maximum` (e.g. a map size the renderer can make)."""

    def parse(text: str) -> int:
        value = positive_int(text)
        if value > maximum:
            raise argparse.ArgumentTypeError(f"expected {what} of at most {maximum}, got {text!r}")
        return value

    parse.__name__ = f"at_most_{maximum}"
    return parse


def video_size(text: str) -> tuple[int, int]:
    """'WxH' (sides multiples of 16)."""
    from cograsp_ms.video import parse_size

    try:
        return parse_size(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def video_fps(text: str) -> int:
    """Frames per second: a divisor of the control rate (a frame every N control steps)."""
    from cograsp_ms.recording import frame_stride
    from cograsp_ms.sim_settings import CONTROL_FREQ

    value = positive_int(text)
    try:
        frame_stride(value, CONTROL_FREQ)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"{err}: {text!r}") from None
    return value


def add_video_arguments(parser: argparse.ArgumentParser) -> None:
    """--video-size WxH and --video-fps N: rendering on the CPU costs by the pixel and by the frame."""
    from cograsp_ms.recording import VIDEO_FPS, VIDEO_SIZE
    from cograsp_ms.sim_settings import CONTROL_FREQ

    parser.add_argument(
        "--video-size", type=video_size, default=VIDEO_SIZE, metavar="WxH", help=f"video resolution (default {VIDEO_SIZE[0]}x{VIDEO_SIZE[1]})"
    )
    parser.add_argument(
        "--video-fps",
        type=video_fps,
        default=VIDEO_FPS,
        metavar="N",
        help=f"frames per second, a divisor of the {CONTROL_FREQ} Hz control rate (default {VIDEO_FPS})",
    )


def add_ray_argument(parser: argparse.ArgumentParser) -> None:
    """`--ray [ADDRESS]`: a local Ray instance ("local"), or the running cluster at ADDRESS
    (ray_jobs.address_of checks that it answers before any work)."""
    parser.add_argument(
        "--ray", nargs="?", const="local", default=None, metavar="ADDRESS", help="run on Ray: a local instance, or join the cluster at HOST:PORT"
    )


def add_radial_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--radial",
        action="store_true",
        help="where a pair gets through neither rigid nor swinging, let a base come in to 0.43 m or go out to 0.67 m from its handle",
    )


def add_team_swing_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--team-swing",
        action="store_true",
        help="where a team of three gets through no rigid formation, let two of its bases swing about their handles",
    )


def planner_config(radial: bool, team_swing: bool = False):
    """The planner's configuration: FAST, the datasets', or with --radial the radial
    refinement too; with --team-swing, teams of three flex as well."""
    from dataclasses import replace

    from cograsp_ms.planning.planner import FAST, RADIAL

    config = RADIAL if radial else FAST
    return replace(config, team_swing=True) if team_swing else config
