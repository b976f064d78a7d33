"""The trajectory files of a run, assembled from its journal.

`trajectory.h5` + `trajectory.json` hold the successful episodes, `failed.h5` +
`failed.json` (only with --keep-failed) the others, both in ManiSkill's trajectory format:
`traj_<episode_id>` groups as RecordEpisode writes them (actions, obs, env_states,
rewards, success, fail, terminated, truncated), and a JSON with `env_info`
(env_id, env_kwargs, max_episode_steps) and one entry per episode (episode_id,
episode_seed, reset_kwargs, control_mode, elapsed_steps, success, fail; `success` is the
executor's verdict: the task's at the end and every per-step check passed). Each episode
entry adds `reason` (cograsp_ms/reasons.py), `pair`, `scenario`, `scenario_index` and
`execution` (the executor's measurements, timings left out); the file adds `cograsp`
(run identity, action layout, code and dependency versions). Episodes are numbered in
split order and nothing depends on the clock, so the same run gives the same bytes.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py

from cograsp_ms.demos.journal import RESULT
from cograsp_ms.writing import atomic_output, write_json_atomic

TIMINGS = ("seconds", "cpu_seconds", "wall_seconds")
"""Result fields that depend on the machine: kept out of the files."""


def write_trajectories(stem: Path, episodes: list[tuple[Path, dict]], header: dict) -> None:
    """`stem`.h5 and `stem`.json from recorded episode folders with their descriptions
    (scenario, pair, ...); the JSON, written last, marks the pair complete."""
    entries = []
    with atomic_output(stem.with_suffix(".h5")) as tmp:
        with h5py.File(tmp, "w") as out:
            for episode_id, (folder, about) in enumerate(episodes):
                with h5py.File(folder / "episode.h5", "r") as src:
                    src.copy(src["traj_0"], out, name=f"traj_{episode_id}")
                recorded = json.loads((folder / "episode.json").read_text())["episodes"][0]
                result = json.loads((folder / RESULT).read_text())
                execution = {k: v for k, v in result.items() if k not in (*TIMINGS, "success", "reason", *about)}
                entries.append(
                    {**recorded, "episode_id": episode_id, "success": result["success"], "reason": result["reason"], **about, "execution": execution}
                )
    write_json_atomic(stem.with_suffix(".json"), {**header, "episodes": entries})
