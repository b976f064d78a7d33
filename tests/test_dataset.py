"""Dataset generation: splits, determinism across backends and worker counts, resume after
kill -9, the stored map equals the task's observation, bad inputs."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import h5py
import numpy as np
import pytest
from conftest import closing

from cograsp_ms.dataset.generate import GenerateOptions, generate
from cograsp_ms.dataset.splits import load_split
from cograsp_ms.dataset.torch_data import ScenarioDataset
from cograsp_ms.specs import SpecError


def test_shipped_splits_have_the_papers_sizes():
    assert len(load_split("train").scenarios) == 576
    assert len(load_split("generalization").scenarios) == 180
    assert 1 <= len(load_split("smoke").scenarios) <= 6


@pytest.mark.parametrize(
    "group, culprit",
    [
        ({"scenes": ["lab"], "objects": ["lab_bar"], "tabels": "all"}, r"groups\[0\]\.tabels: unknown field \(did you mean 'tables'\?\)"),
        ({"scenes": ["lab"], "objects": ["lab_bar"], "tables": [3]}, r"groups\[0\]\.tables\[0\]: expected an index in 0\.\.0"),
        ({"scenes": ["nowhere"], "objects": ["lab_bar"]}, r"groups\[0\]\.scenes\[0\]: nowhere: unknown scene name"),
        ({"scenes": ["lab"], "objects": ["mine.json"]}, r"mine\.json: file not found"),
        ({"scenes": ["lab"], "objects": ["lab_bar"], "yaws": 24, "yaw_indices": [24]}, r"groups\[0\]\.yaw_indices\[0\]"),
        ({"scenes": ["lab"], "objects": ["lab_bar"], "yaws": 1e20}, r"groups\[0\]\.yaws: expected an integer"),
        ({"scenes": ["train_a"] * 100, "objects": ["long_bar"] * 3, "yaws": 3600}, r"groups\[0\]: 6480000 scenarios .* maximum of 100000"),
    ],
)
def test_bad_split_files_name_file_and_field(tmp_path, group, culprit):
    path = tmp_path / "mine_split.json"
    path.write_text(json.dumps({"name": "mine", "groups": [group]}))
    with pytest.raises(SpecError, match=culprit):
        load_split(str(path))


def test_every_yaw_is_still_checked_where_the_object_may_reach_a_wall(tmp_path):
    """The lab's table moved next to its top wall: the disc the bar sweeps reaches the
    wall, so each yaw is validated itself, and the first at which the bar pokes into the
    wall is refused (a split is validated per placement only where no yaw can fail)."""
    from cograsp_ms.paths import ASSET_DIR

    scene = json.loads((ASSET_DIR / "scenes" / "lab.json").read_text())
    scene["tables"][0]["centre"] = [1.9, 3.35]  # the 1.2 m bar reaches y = 3.95 across, the wall starts at 3.85
    (tmp_path / "near.json").write_text(json.dumps(scene))
    split = {"name": "near", "groups": [{"scenes": ["near.json"], "objects": ["long_bar"], "tables": [0], "yaws": 24}]}
    (tmp_path / "split.json").write_text(json.dumps(split))
    with pytest.raises(SpecError, match=r"scenario near/long_bar/t0/y\d+of24 is invalid: .*overlaps a wall"):
        load_split(str(tmp_path / "split.json"))


def test_user_split_over_her_own_files(tmp_path):
    from cograsp_ms.paths import ASSET_DIR

    (tmp_path / "my_bar.json").write_text((ASSET_DIR / "objects" / "lab_bar.json").read_text())
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"name": "mine", "groups": [{"scenes": ["lab"], "objects": ["my_bar.json"], "yaws": 24, "yaw_indices": [0]}]}))
    split = load_split(str(path))
    assert [s.key() for s in split.scenarios] == ["lab/my_bar/t0/y0of24"]


def test_file_holds_the_schema(smoke_dataset):
    path, summary = smoke_dataset
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == "cograsp-ms-dataset" and f.attrs["split_name"] == "smoke"
        assert f.attrs["content_sha256"] == summary["content_sha256"]
        for key in ("git_commit", "dependencies", "planner_config", "seed", "schema_version", "split_sha256", "reason_names"):
            assert key in f.attrs, key
        g = f["scenarios"]["000000"]
        m = g["G"].shape[0]
        assert g["map"].shape == (224, 224, 3) and g["map"].dtype == np.uint8
        assert g["S"].shape == (m, m) and g["S"].dtype == bool and g["reason"].dtype == np.int8
        assert np.all(np.abs(g["G"][:, :4]) <= 1) and g["V"].shape[1] == 2
        S = g["S"][()]
        assert np.array_equal(S, S.T) and not S.diagonal().any()
    assert summary["scenarios"] == 4 and summary["feasible"] > 0


def test_stored_map_is_the_tasks_observation(smoke_dataset):
    path, _ = smoke_dataset
    entry = load_split("smoke").scenarios[2]
    with h5py.File(path, "r") as f:
        stored = f["scenarios"]["000002"]["map"][()]
    with closing(
        gym.make(
            "CoGraspTransport-v1",
            scene=entry.scene,
            object=entry.object,
            table=entry.table,
            yaw_rad=entry.yaw,
            obs_mode="rgb",
            sim_backend="cpu",
            render_backend="cpu",
        )
    ) as env:
        obs, _ = env.reset(seed=0)
        seen = obs["sensor_data"]["map_camera"]["rgb"][0].cpu().numpy()
    assert np.array_equal(stored, seen)


def test_torch_dataset_items(smoke_dataset):
    path, _ = smoke_dataset
    data = ScenarioDataset(path)
    item = data[1]
    assert item["map"].shape == (3, 224, 224) and 0 <= item["map"].min() and item["map"].max() <= 1
    assert item["G"].shape[0] == item["S"].shape[0] == item["handle"].shape[0]

    from cograsp_ms.dataset.info import describe

    assert describe(path)["physical_scenarios"] == 2  # lab_bar at 0, 90, 180, 270 degrees: twins at half turns


def test_existing_file_of_another_run_or_corrupt_is_refused(smoke_dataset, tmp_path):
    path, _ = smoke_dataset
    before = path.read_bytes()
    with pytest.raises(SpecError, match="another run .*seed"):
        generate(load_split("smoke"), path, GenerateOptions(seed=3))
    corrupt = tmp_path / "corrupt.h5"
    corrupt.write_bytes(b"not hdf5")
    with pytest.raises(SpecError, match="corrupt.h5: not a readable CoGrasp-MS dataset"):
        generate(load_split("smoke"), corrupt, GenerateOptions())
    assert path.read_bytes() == before and corrupt.read_bytes() == b"not hdf5"


def test_generate_radial_labels_with_the_radial_modes_and_records_them(smoke_dataset, tmp_path, capsys):
    """`cograsp generate --radial`: the file records the radial modes the planner labelled
    with; in the lab no pair needs a base to move along its arm, so the labels are the plain
    file's; and the plain file is not taken for the radial run's output."""
    from cograsp_ms.cli import main
    from cograsp_ms.planning.planner import RADIAL

    path, _ = smoke_dataset
    argv = ["generate", "--split", "smoke", "--limit", "1", "--workers", "1", "--radial", "--json", "--out"]
    assert main([*argv, str(tmp_path / "radial.h5")]) == 0
    with h5py.File(tmp_path / "radial.h5") as radial, h5py.File(path) as plain:
        assert json.loads(radial.attrs["planner_config"])["radial_m"] == list(RADIAL.radial_m) != []
        assert json.loads(plain.attrs["planner_config"])["radial_m"] == []
        for name in ("reason", "S", "G"):
            assert np.array_equal(radial["scenarios/000000"][name][()], plain["scenarios/000000"][name][()])
    before = path.read_bytes()
    capsys.readouterr()
    assert main([*argv, str(path)]) == 2 and "planner_config" in capsys.readouterr().err and path.read_bytes() == before


def _descendants(pid: int) -> set[int]:
    """Every process below `pid`, from /proc."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, frontier = set(), [pid]
    while frontier:
        children = parents.get(frontier.pop(), [])
        found.update(children)
        frontier += children
    return found


def _running(pids) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


def _gone_within(pids, seconds: float) -> set[int]:
    deadline = time.monotonic() + seconds
    while _running(pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return _running(pids)


@pytest.mark.parametrize("how", ["SIGKILL to the parent alone", "Ctrl-C"])
def test_an_interrupted_or_killed_run_leaves_no_process_and_resumes_to_the_same_file(smoke_dataset, tmp_path, how):
    """Its workers and the renderer end within 5 s of a Ctrl-C (exit 130) or of the parent's
    death (SIGKILL, nothing sent to them), and the same command then finishes the file."""
    _, reference = smoke_dataset
    out = tmp_path / "run.h5"
    cmd = [str(Path(sys.executable).parent / "cograsp"), "generate", "--split", "smoke", "--out", str(out), "--workers", "2", "--json"]
    victim = subprocess.Popen(
        cmd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    journal = tmp_path / "run.h5.partial"
    deadline = time.monotonic() + 300
    # Killed as the first record lands: the maps come last and the smoke's four records land
    # within about 1.5 s of each other, so any later moment can be after the run's end.
    while victim.poll() is None and not list(journal.glob("*.npz")) and time.monotonic() < deadline:
        time.sleep(0.02)
    workers = _descendants(victim.pid)
    assert len(workers) >= 3 and victim.poll() is None  # two labellers and the renderer, mid-run
    if how == "Ctrl-C":
        os.kill(victim.pid, signal.SIGINT)
        assert victim.wait(timeout=5) == 130 and victim.stderr.read().strip() == "cograsp generate: interrupted"
    else:
        os.kill(victim.pid, signal.SIGKILL)
        victim.wait()
    assert _gone_within(workers, 5.0) == set()
    assert not out.exists() and journal.is_dir()
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout.strip().splitlines()[-1])["content_sha256"] == reference["content_sha256"]
    assert [p.name for p in tmp_path.iterdir()] == ["run.h5"]


def test_labels_do_not_depend_on_numpys_cpu_dispatch(tmp_path):
    """The content hash must be the same on every x86 machine: numpy picks its SIMD loops
    (AVX-512 among them, not all correctly rounded) by the CPU, so label a scenario with the
    machine's own dispatch and with the AVX-512 and AVX2 loops switched off. Candidates,
    labels and reasons are what numpy computes (the map is rendered by Vulkan), so the
    label files must be equal byte for byte."""
    files = []
    for k, disabled in enumerate(("", "X86_V4", "X86_V3 X86_V4")):
        env = {**os.environ, "NPY_DISABLE_CPU_FEATURES": disabled}
        out = tmp_path / f"dispatch{k}.json"
        cmd = [sys.executable, "-m", "cograsp_ms.cli", "label", "--scene", "lab", "--object", "lab_bar", "--yaw", "0", "--labels-out", str(out)]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
        assert done.returncode == 0, done.stderr[-2000:]
        files.append(out.read_bytes())
    assert files[0] == files[1] == files[2] and b'"S"' in files[0]


def _damaged_copies(source, folder):
    """(one group deleted, bytes of one record's candidates flipped, only the attributes)."""
    import shutil

    deleted, flipped, bare = folder / "deleted.h5", folder / "flipped.h5", folder / "bare.h5"
    for path in (deleted, flipped):
        shutil.copy(source, path)
    with h5py.File(deleted, "a") as f:
        del f["scenarios"]["000002"]
    with h5py.File(flipped, "r") as f:
        offset = f["scenarios"]["000001"]["G"].id.get_offset()  # contiguous, uncompressed: damage reads back silently
    with open(flipped, "r+b") as fh:
        fh.seek(offset + 8)
        fh.write(bytes(b ^ 0xFF for b in fh.read(4)))
    with h5py.File(source, "r") as f, h5py.File(bare, "w") as g:
        g.attrs.update(f.attrs)
    return {
        "deleted": (deleted, "scenario group 000002 is missing"),
        "flipped": (flipped, "000001 does not match its checksum"),
        "bare": (bare, "no scenarios group"),
    }


def test_damaged_datasets_are_refused_in_one_line_by_every_reader(smoke_dataset, tmp_path, capsys):
    from cograsp_ms.cli import main
    from cograsp_ms.paths import ASSET_DIR

    path, reference = smoke_dataset
    assert main(["dataset-info", str(path), "--verify", "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["verified"] is True
    model = str(ASSET_DIR / "models" / "ce_train_quarter.pt")
    for kind, (damaged, says) in _damaged_copies(path, tmp_path).items():
        before = sorted(p.name for p in tmp_path.iterdir())
        for argv in (
            ["dataset-info", str(damaged), "--verify"],
            ["train", "--data", str(damaged), "--out", str(tmp_path / "run")],
            ["evaluate-model", "--data", str(damaged), "--model", model, "--split", "all"],
            ["pretrain-map", "--data", str(damaged), "--out", str(tmp_path / "enc.pt")],
        ):
            assert main(argv) == 2, (kind, argv)
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and str(damaged) in err[0] and says in err[0], (kind, argv, err)
        assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
    # without --verify the cheap checks still catch a missing group
    assert main(["dataset-info", str(tmp_path / "deleted.h5")]) == 2 and "damaged dataset" in capsys.readouterr().err


def test_merged_dataset_holds_every_input_in_order_and_refuses_files_made_otherwise(smoke_dataset, tmp_path, capsys):
    import shutil

    from cograsp_ms.cli import main
    from cograsp_ms.dataset.store import content_sha256, verify

    path, summary = smoke_dataset
    copy = tmp_path / "copy.h5"
    shutil.copy(path, copy)
    out = tmp_path / "merged.h5"
    assert main(["merge-datasets", str(path), str(copy), "--out", str(out), "--json"]) == 0
    merged = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    n = summary["scenarios"]
    assert merged["scenarios"] == 2 * n and verify(out) == merged["content_sha256"]
    with h5py.File(path, "r") as a, h5py.File(out, "r") as m:
        records = [{k: a["scenarios"][name][k][()] for k in ("map", "G", "handle", "S", "reason")} for name in sorted(a["scenarios"])]
        assert merged["content_sha256"] == content_sha256(records + records)
        copied, original = m["scenarios"][f"{n:06d}"].attrs, a["scenarios"]["000000"].attrs
        assert sorted(copied) == sorted(original) and all(np.array_equal(copied[k], original[k]) for k in original)
        assert [s["content_sha256"] for s in json.loads(m.attrs["merged_from"])] == [summary["content_sha256"]] * 2
    with h5py.File(copy, "a") as f:
        f.attrs["map_size"] = 112
    assert main(["merge-datasets", str(path), str(copy), "--out", str(tmp_path / "other.h5")]) == 2
    assert "map_size differs" in capsys.readouterr().err and not (tmp_path / "other.h5").exists()
    assert main(["merge-datasets", str(path), str(out), "--out", str(out)]) == 2
    assert "is one of the inputs" in capsys.readouterr().err
