"""`cograsp replay`: ManiSkill's replay tool on a demonstration file, and how far the
replay drifted from the recording.

The tool (`mani_skill.trajectory.replay_trajectory`) makes the env from the file's env
kwargs in the chosen observation mode, flattens the Dict action space as the file is
flattened, resets every episode with its reset kwargs and steps its actions; with
`use_env_states` it sets each recorded env state after the step (the recorded
observation is the one the step produced from the previous recorded state). It names its
output after the control mode, a dict's repr for two agents; this front end renames it to
`<stem>.<obs_mode>.pd_joint_pos_base_pose.physx_cpu.h5` (+ .json) and compares the
object's position in the replayed env states with the recorded ones.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

from cograsp_ms.demos.actions import AGENT_KEYS
from cograsp_ms.demos.episode import CONTROL_MODE
from cograsp_ms.errors import InputError
from cograsp_ms.writing import remove_stale, staging_prefix

OBJECT_STATE = "env_states/actors/object"
"""Per step: the object's pose (position, quaternion) and velocities."""


def replay(
    traj_path: str | Path,
    obs_mode: str,
    use_env_states: bool = False,
    use_first_env_state: bool = False,
    count: int | None = None,
    map_size: int | None = None,
    wrist_size: int | None = None,
    quiet: bool = False,
) -> dict:
    """Replay the episodes (failed replays are kept and counted, so drift is measured on
    all), the map camera `map_size` and the wrist cameras `wrist_size` pixels square
    where given; the summary with each episode's drift. The tool runs in a staging folder
    beside the file (a link to the .h5, the .json with those camera kwargs), so a killed
    replay leaves no partial output."""
    source = Path(traj_path)
    meta = _metadata(source)
    from mani_skill.trajectory import replay_trajectory as tool

    stem = source.name.split(".")[0]
    target = source.with_name(f"{stem}.{obs_mode}.{CONTROL_MODE}.physx_cpu.h5")
    hidden = target.with_suffix("")  # the tool finds the JSON by replacing ".h5" anywhere in the path
    remove_stale(hidden, "recording")
    staging = Path(tempfile.mkdtemp(prefix=staging_prefix(hidden, "recording"), dir=source.parent))
    try:
        link = staging / f"{stem}.h5"
        link.symlink_to(source.resolve())
        link.with_suffix(".json").write_text(json.dumps(with_cameras(meta, map_size, wrist_size)))
        args = tool.Args(
            traj_path=str(link),
            sim_backend=meta["env_info"]["env_kwargs"].get("sim_backend"),
            obs_mode=obs_mode,
            use_env_states=use_env_states,
            use_first_env_state=use_first_env_state,
            save_traj=True,
            count=count,
            allow_failure=True,
        )
        with _quiet(quiet):
            tool.main(args)
        produced = f"{stem}.{obs_mode}.{meta['episodes'][0]['control_mode']}.physx_cpu"
        for suffix in (".h5", ".json"):
            os.replace(staging / f"{produced}{suffix}", target.with_suffix(suffix))
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    drift = object_drift(source, target)
    replayed = json.loads(target.with_suffix(".json").read_text())["episodes"]
    return {
        "out": str(target),
        "episodes": len(replayed),
        "replay_successes": sum(bool(e.get("success")) for e in replayed),
        "object_drift_max_m": max(d["max_m"] for d in drift),
        "object_final_error_max_m": max(d["final_m"] for d in drift),
        "per_episode": drift,
    }


def with_cameras(meta: dict, map_size: int | None, wrist_size: int | None) -> dict:
    """The file's JSON with its env kwargs sizing the cameras (ManiSkill's `sensor_configs`
    keyed by camera uid for the wrist cameras)."""
    kwargs = dict(meta["env_info"]["env_kwargs"])
    if map_size is not None:
        kwargs["map_size"] = map_size
    if wrist_size is not None:
        kwargs["sensor_configs"] = {f"{key}-wrist_camera": dict(width=wrist_size, height=wrist_size) for key in AGENT_KEYS}
    return {**meta, "env_info": {**meta["env_info"], "env_kwargs": kwargs}}


def _metadata(source: Path) -> dict:
    """The file's JSON, or an InputError naming the file (checked before any work)."""
    meta = source.with_suffix(".json")
    if source.suffix != ".h5" or not source.is_file() or not meta.is_file():
        raise InputError(f"{source}: expected a trajectory .h5 with its .json beside it")
    try:
        data = json.loads(meta.read_text())
        episodes = data["episodes"]
        with h5py.File(source, "r") as f:
            missing = [e["episode_id"] for e in episodes if f"traj_{e['episode_id']}/{OBJECT_STATE}" not in f]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise InputError(f"{source}: not a readable trajectory file pair ({err})") from None
    if not episodes:
        raise InputError(f"{meta}: episodes: the file holds no episode")
    if missing:
        raise InputError(f"{source}: traj_{missing[0]}: no recorded env states of the object")
    return data


def object_drift(recorded: Path, replayed: Path) -> list[dict]:
    """Per replayed episode (matched by its seed): the largest and the final distance
    between the object's replayed and recorded positions."""
    by_seed = {e["episode_seed"]: e["episode_id"] for e in json.loads(recorded.with_suffix(".json").read_text())["episodes"]}
    out = []
    with h5py.File(recorded, "r") as original, h5py.File(replayed, "r") as replay:
        for e in json.loads(replayed.with_suffix(".json").read_text())["episodes"]:
            source_id = by_seed[e["episode_seed"]]
            ours = original[f"traj_{source_id}/{OBJECT_STATE}"][:, :3]
            theirs = replay[f"traj_{e['episode_id']}/{OBJECT_STATE}"][:, :3]
            n = min(len(ours), len(theirs))
            distance = np.linalg.norm(theirs[:n] - ours[:n], axis=1)
            out.append({"episode_id": source_id, "steps": n - 1, "max_m": float(distance.max()), "final_m": float(distance[-1])})
    return out


@contextlib.contextmanager
def _quiet(quiet: bool):
    """The tool's prints and progress bars: on stderr (stdout's last line is the summary),
    or, when quiet, nowhere (its logged warnings still reach stderr)."""
    with open(os.devnull, "w") as null:
        with contextlib.redirect_stdout(null if quiet else sys.stderr), contextlib.redirect_stderr(null if quiet else sys.stderr):
            yield
