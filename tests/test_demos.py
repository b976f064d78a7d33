"""Demonstration files (issue 14): `cograsp demos` records executed carries as ManiSkill
trajectory files, survives a kill, and `cograsp replay` (ManiSkill's replay tool)
reproduces them with env states into rgb, the map camera included."""

import json
import os
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from cograsp_ms import cli
from cograsp_ms.specs import SpecError

DEMOS = ["demos", "--split", "smoke", "--limit", "1", "--per-scenario", "2", "--seed", "2", "--workers", "1"]
"""Two short carries (about 22 s each) of the first smoke scenario."""
SMALL_CAMERAS = ["--map-size", "64", "--wrist-size", "32"]
"""Replayed images small enough for a test (rendering on the CPU dominates a replay)."""


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(
    "argv, culprit",
    [
        (["demos", "--split", "nosuch", "--out", "{tmp}/d"], "nosuch"),
        (["demos", "--split", "smoke", "--out", "{tmp}/d", "--policy", "no_such_module:Policy"], "--policy"),
        (["replay", "{tmp}/missing.h5"], "missing.h5"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_leaves_nothing(capsys, tmp_path, argv, culprit):
    code, _, err = run_cli(capsys, *(a.format(tmp=tmp_path) for a in argv))
    assert code == 2 and len(err.strip().splitlines()) == 1 and culprit in err, err
    assert list(tmp_path.iterdir()) == []


def test_bad_obs_mode_is_named(capsys, tmp_path):
    with pytest.raises(SystemExit) as stop:
        cli.main(["demos", "--split", "smoke", "--out", str(tmp_path / "d"), "--obs-mode", "rgbx"])
    assert stop.value.code == 2 and "--obs-mode" in capsys.readouterr().err


def test_files_are_assembled_alike_and_failures_kept_only_on_request(monkeypatch, tmp_path):
    """Journal and assembly without physics: `record` replaced by one that writes a tiny
    episode and fails every second one."""
    from cograsp_ms.dataset.splits import load_split
    from cograsp_ms.demos import collect, episode

    def fake_record(scenario, pair, plan, seed, folder, obs_mode, map_size):
        calls.append(seed)
        with h5py.File(folder / "episode.h5", "w") as f:
            f.create_dataset("traj_0/actions", data=np.full((3, 26), len(calls), np.float32))
        (folder / "episode.json").write_text(json.dumps({"episodes": [{"episode_id": 0, "episode_seed": seed, "elapsed_steps": 3}]}))
        ok = len(calls) % 2 == 1
        return {"success": ok, "reason": "ok" if ok else "grasp_slip", "max_slip_m": 0.001, "seconds": 1.0, "cpu_seconds": 1.0}

    monkeypatch.setattr(episode, "record", fake_record)
    split, files = load_split("smoke"), []
    for run in ("a", "b"):
        calls = []
        options = collect.DemoOptions(per_scenario=3, limit=1, keep_failed=run == "a")
        summary = collect.collect(split, tmp_path / run, options)
        assert (summary["demonstrations"], summary["failed"], summary["reasons"]) == (2, 1, {"ok": 2, "grasp_slip": 1})
        files.append({p.name: p.read_bytes() for p in (tmp_path / run).iterdir()})
    assert sorted(files[0]) == ["failed.h5", "failed.json", "trajectory.h5", "trajectory.json"]
    assert files[0]["trajectory.h5"] == files[1]["trajectory.h5"] and sorted(files[1]) == ["trajectory.h5", "trajectory.json"]
    failed = json.loads(files[0]["failed.json"])["episodes"]
    assert [(e["episode_id"], e["success"], e["reason"]) for e in failed] == [(0, False, "grasp_slip")]
    assert "seconds" not in failed[0]["execution"] and failed[0]["execution"]["max_slip_m"] == 0.001
    kept = json.loads(files[0]["trajectory.json"])["episodes"]
    assert [e["episode_id"] for e in kept] == [0, 1] and len({e["episode_seed"] for e in kept}) == 2
    calls = []
    assert collect.collect(split, tmp_path / "b", collect.DemoOptions(per_scenario=3, limit=1))["demonstrations"] == 2
    assert calls == []  # a finished run is read back, not recorded again
    with pytest.raises(SpecError, match="per_scenario"):
        collect.collect(split, tmp_path / "b", collect.DemoOptions(per_scenario=2, limit=1))


def _kill_after_first_episode(out):
    """Start the recording in a process and kill it (SIGKILL) once its first episode is in."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    child = subprocess.Popen(
        [sys.executable, "-m", "cograsp_ms.cli", *DEMOS, "--out", str(out), "--json"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    first = out / ".journal" / "s000000-000"
    while not first.exists() and child.poll() is None:
        time.sleep(0.1)
    child.kill()
    child.wait()
    assert first.exists(), "the recording ended before its first episode"


def test_record_resume_and_replay_with_env_states_into_rgb(capsys, tmp_path):
    out = tmp_path / "demos"
    _kill_after_first_episode(out)
    code, stdout, _ = run_cli(capsys, *DEMOS, "--out", out, "--json")
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert code == 0 and summary["resumed_episodes"] == 1 and summary["demonstrations"] == 2, summary
    assert sorted(p.name for p in out.iterdir()) == ["trajectory.h5", "trajectory.json"]  # journal and staging gone

    meta = json.loads((out / "trajectory.json").read_text())
    assert meta["env_info"]["env_id"] == "CoGraspTransport-v1"
    assert meta["env_info"]["env_kwargs"]["control_mode"] == "pd_joint_pos_base_pose"
    layout = meta["cograsp"]["action_layout"]
    recorded = []
    with h5py.File(out / "trajectory.h5", "r") as f:
        for e in meta["episodes"]:
            assert e["reset_kwargs"]["seed"] == e["episode_seed"] and len(e["reset_kwargs"]["options"]["robot_poses"]) == 2
            assert e["success"] and e["reason"] == "ok" and e["scenario"] == "lab/lab_bar/t0/y0of24"
            traj = f[f"traj_{e['episode_id']}"]
            assert traj["actions"].shape == (e["elapsed_steps"], len(layout)) == (e["elapsed_steps"], 26)
            recorded.append(traj["env_states/actors/object"][-1, :3])

    # the episode the killed process recorded, replayed (the resumed one was recorded alike)
    code, stdout, _ = run_cli(
        capsys, "replay", out / "trajectory.h5", "--use-env-states", "--obs-mode", "rgb", *SMALL_CAMERAS, "--count", "1", "--json"
    )
    replay = json.loads(stdout.strip().splitlines()[-1])
    assert code == 0 and replay["episodes"] == 1, replay
    with h5py.File(replay["out"], "r") as f:
        for e, final in zip(json.loads(open(replay["out"].replace(".h5", ".json")).read())["episodes"], recorded):
            traj = f[f"traj_{e['episode_id']}"]
            assert np.linalg.norm(traj["env_states/actors/object"][-1, :3] - final) < 0.01
            images = traj["obs/sensor_data"]
            assert images["map_camera/rgb"].shape == (e["elapsed_steps"] + 1, 64, 64, 3)
            assert images["map_camera/rgb"][-1].std() > 0  # a picture, not a blank
            for k in (0, 1):
                assert images[f"dingo_gen3lite-{k}-wrist_camera/rgb"].shape == (e["elapsed_steps"] + 1, 32, 32, 3)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
