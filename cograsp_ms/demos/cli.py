"""The demonstration subcommands of `cograsp`: `demos` and `replay` (cograsp_ms/cli.py
adds them beside the others)."""

from __future__ import annotations

import argparse
import os

from cograsp_ms.cli_args import add_ray_argument, positive_int, seed
from cograsp_ms.progress import terminal_progress, tqdm_bar

MODES = ("state", "state_dict", "none", "sensor_data", "pointcloud", "rgbd")
TEXTURES = ("rgb", "depth", "segmentation", "position", "normal", "albedo")


def _obs_mode(text: str) -> str:
    """A ManiSkill observation mode: one of MODES, or textures (and state) joined by '+'."""
    parts = text.split("+")
    if text in MODES or all(p in TEXTURES or p in ("state", "state_dict") for p in parts) and any(p in TEXTURES for p in parts):
        return text
    raise argparse.ArgumentTypeError(f"{text!r} is not a ManiSkill observation mode ({', '.join(MODES)}, or '+'-joined {', '.join(TEXTURES)})")


def add_parsers(sub, add_output) -> None:
    demos = sub.add_parser("demos", help="executed carries of a split saved as ManiSkill trajectory files (trajectory.h5 + .json)")
    demos.add_argument("--split", required=True, help="shipped split name (train, generalization, lab, smoke) or a split .json")
    add_output(demos, "--out", folder=True, required=True, help="folder for trajectory.h5/.json; a killed run resumes with the same command")
    demos.add_argument("--policy", default="random", help="pair policy: random (default, seeded), ce, brute_force, oracle, or MODULE:CLASS")
    demos.add_argument("--model", default=None, help="CE checkpoint for the ce policy (default: the bundled one)")
    demos.add_argument(
        "--per-scenario",
        type=positive_int,
        default=1,
        help="the first N pairs of the policy's order that the planner can carry are executed, per scenario (default 1)",
    )
    demos.add_argument(
        "--obs-mode", type=_obs_mode, default="state", help="observations stored while recording (default state; replay converts to any other)"
    )
    demos.add_argument("--map-size", type=positive_int, default=224, help="side of the map camera image in pixels (default 224)")
    demos.add_argument("--limit", type=positive_int, default=None, help="only the first N scenarios of the split")
    demos.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1, help="recording processes (default: the core count)")
    add_ray_argument(demos)
    demos.add_argument("--seed", type=seed, default=0, help="seeds the pair order and the episodes' reset seeds")
    demos.add_argument("--keep-failed", action="store_true", help="also write failed episodes (failed.h5/.json, each with its reason)")
    demos.add_argument("--overwrite", action="store_true", help="replace files or an unfinished run of other settings at --out")
    demos.set_defaults(handler=_demos)

    replay = sub.add_parser("replay", help="ManiSkill's replay tool on a trajectory file, into any observation mode, with drift")
    replay.add_argument("traj", help="trajectory .h5 (its .json beside it)")
    replay.add_argument("--obs-mode", type=_obs_mode, default="rgb", help="observation mode of the replayed file (default rgb)")
    how = replay.add_mutually_exclusive_group()
    how.add_argument("--use-env-states", action="store_true", help="set every recorded env state (exact); default: replay the actions")
    how.add_argument("--use-first-env-state", action="store_true", help="set the first recorded env state, then replay the actions")
    replay.add_argument("--count", type=positive_int, default=None, help="only the first N episodes")
    replay.add_argument("--map-size", type=positive_int, default=None, help="map camera image side in pixels (default: the file's)")
    replay.add_argument("--wrist-size", type=positive_int, default=None, help="wrist camera image side in pixels (default 128)")
    replay.set_defaults(handler=_replay)


def _demos(args) -> dict:
    from cograsp_ms.dataset.splits import load_split
    from cograsp_ms.demos.collect import DemoOptions, collect
    from cograsp_ms.policies.pair_policies import load_policy
    from cograsp_ms.ray_jobs import address_of

    split = load_split(args.split)
    load_policy(args.policy, args.model)  # a bad spec or checkpoint fails here, before any work
    options = DemoOptions(
        policy=args.policy,
        model=args.model,
        per_scenario=args.per_scenario,
        obs_mode=args.obs_mode,
        map_size=args.map_size,
        limit=args.limit,
        seed=args.seed,
        workers=args.workers,
        keep_failed=args.keep_failed,
        overwrite=args.overwrite,
        use_ray=args.ray is not None,
        ray_address=address_of(args.ray),
    )
    with terminal_progress(args.json, lambda: tqdm_bar(f"demos {split.name}")) as bar:
        summary = collect(split, args.out, options, progress=bar)
    if not args.json:
        per_demo = "" if summary["seconds_per_demo"] is None else f", {summary['seconds_per_demo']:.1f} s per demonstration"
        print(
            f"{summary['trajectory']}: {summary['demonstrations']} demonstrations of {summary['episodes']} episodes "
            f"({summary['failed']} failed){per_demo}"
        )
    return summary


def _replay(args) -> dict:
    from cograsp_ms.demos.replay import replay

    summary = replay(
        args.traj, args.obs_mode, args.use_env_states, args.use_first_env_state, args.count, args.map_size, args.wrist_size, quiet=args.json
    )
    if not args.json:
        print(
            f"{summary['out']}: {summary['episodes']} episodes ({summary['replay_successes']} succeeded on replay), object "
            f"within {summary['object_final_error_max_m'] * 1000:.2f} mm of the recording at the end "
            f"(at most {summary['object_drift_max_m'] * 1000:.2f} mm on the way)"
        )
    return summary
