"""Bad input never reaches a traceback (issue 9, items 1-4).

Each bad input gets exit code 2 and one error line naming the argument, or the file and
field, checked before any work starts, and leaves nothing behind. The CLI runs in-process
(`cograsp_ms.cli.main`) except where the console script itself is under test (Ctrl-C,
one smoke case); the `bad` and `result` fixtures make planning or physics a test failure.
"""

import copy
import json
import os
import signal
import stat
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import pytest

from cograsp_ms import cli, writing
from cograsp_ms.paths import ASSET_DIR

CLI = str(Path(sys.executable).with_name("cograsp"))
OBJECT = json.loads((ASSET_DIR / "objects" / "lab_bar.json").read_text())
SCENE = json.loads((ASSET_DIR / "scenes" / "lab.json").read_text())
LAB = ["--scene", "lab", "--object", "lab_bar"]


def listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def write_spec(folder: Path, data, name: str) -> Path:
    path = folder / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def edited(template: dict, edit) -> dict:
    data = copy.deepcopy(template)
    edit(data)
    return data


def _refuse(*args, **kwargs):
    raise AssertionError("bad input reached planning or physics")


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    """The CLI in-process: (exit code, stdout, stderr)."""
    try:
        code = cli.main([str(a) for a in argv])
    except SystemExit as stop:  # argparse's refusals
        code = stop.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


@pytest.fixture
def no_physics(monkeypatch):
    import gymnasium

    monkeypatch.setattr(gymnasium, "make", _refuse)


@pytest.fixture
def result(capsys, monkeypatch, no_physics):
    """Runs the CLI in-process with planning and physics forbidden."""
    from cograsp_ms.planning.planner import TransportPlanner

    monkeypatch.setattr(TransportPlanner, "plan", _refuse)
    return lambda *argv: run_cli(capsys, *argv)


@pytest.fixture
def bad(result, tmp_path):
    """Runs a bad command line: exit 2, one stderr line naming every `culprit`, nothing
    new in `watch` (default tmp_path: no output, no temporary file). Returns the line."""

    def run(*argv, culprit=(), watch=tmp_path):
        before = listing(watch)
        code, out, err = result(*argv)
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1, err
        assert all(name in lines[0] for name in culprit), (culprit, lines[0])
        assert listing(watch) == before
        return lines[0]

    return run


@pytest.fixture
def public_dir():
    """A folder an unprivileged user can reach (pytest's tmp_path is private to root)."""
    with tempfile.TemporaryDirectory() as folder:
        os.chmod(folder, 0o755)
        yield Path(folder)


@contextmanager
def unprivileged():
    """Run as an ordinary user: root ignores permission bits, a user does not."""
    if os.geteuid() != 0:
        yield
        return
    os.seteuid(65534)
    try:
        yield
    finally:
        os.seteuid(0)


def dead_pid() -> int:
    child = subprocess.Popen(["true"])
    child.wait()
    return child.pid


# ---------------------------------------------------------------- item 1: --pair, outputs, spec files, Ctrl-C
@pytest.mark.parametrize("command", ["plan", "execute"])
@pytest.mark.parametrize("pair, culprit", [((-14, 7), -14), ((0, 99), 99), ((3, -1), -1)])
def test_pair_out_of_range_is_rejected_alike_by_plan_and_execute(bad, command, pair, culprit):
    line = bad(command, *LAB, "--pair", *pair)
    assert line == f"cograsp {command}: error: --pair: candidate index {culprit} out of range 0..13 (the scenario has 14 grasp candidates)"


@pytest.mark.parametrize("command", ["plan", "execute"])
def test_a_triple_is_checked_like_a_pair_and_not_given_with_one(bad, command):
    line = bad(command, *LAB, "--triple", 0, 3, 14)
    assert line == f"cograsp {command}: error: --triple: candidate index 14 out of range 0..13 (the scenario has 14 grasp candidates)"
    bad(command, *LAB, "--pair", 0, 7, "--triple", 0, 3, 7, culprit=("--triple", "not allowed with", "--pair"))
    bad(command, *LAB, culprit=("one of the arguments --pair --triple is required",))


def test_output_naming_an_existing_folder(bad, tmp_path):
    (tmp_path / "taken").mkdir()
    bad("candidates", *LAB, "--plot", tmp_path / "taken", culprit=("--plot", "is a folder"))
    bad("show", *LAB, "--out", tmp_path / "taken", culprit=("--out", "is a folder"))


def test_output_under_a_parent_that_is_a_file(bad, tmp_path):
    (tmp_path / "file").write_text("")
    bad("label", *LAB, "--labels-out", tmp_path / "file" / "labels.json", culprit=("--labels-out", "is a file, not a folder"))
    bad("demo", "--out", tmp_path / "file" / "demo", culprit=("--out", "is a file, not a folder"))


def test_output_folder_that_is_a_file(bad, tmp_path):
    (tmp_path / "file").write_text("")
    bad("execute", *LAB, "--pair", 0, 7, "--video", tmp_path / "file", culprit=("--video", "is a file, expected a folder"))
    bad("demo", "--out", tmp_path / "file", culprit=("--out", "is a file, expected a folder"))


def test_output_in_a_read_only_folder_writes_nothing(bad, public_dir):
    readonly = public_dir / "ro"
    readonly.mkdir(mode=0o555)
    trajectory = public_dir / "ok.json"
    with unprivileged():
        line = bad(
            "plan",
            *LAB,
            "--pair",
            0,
            7,
            "--trajectory-out",
            trajectory,
            "--plot",
            readonly / "p.png",
            culprit=("--plot", "cannot write"),
            watch=public_dir,
        )
        bad("execute", *LAB, "--pair", 0, 7, "--video", readonly / "videos", culprit=("--video", "cannot write"), watch=public_dir)
    assert str(readonly / "p.png") in line
    assert listing(public_dir) == ["ro"]


@pytest.mark.parametrize(
    "content, problem",
    [
        (b"\xff\xfe{}", "not UTF-8 text"),
        (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
        (b'{"polygon": ' + b"1" * 5000 + b"}", "not valid JSON"),
        (b"{not json", "not valid JSON"),
        (b"[1, 2]", "expected a JSON object"),
    ],
)
def test_unparsable_spec_file(bad, tmp_path, content, problem):
    path = tmp_path / "obj.json"
    path.write_bytes(content)
    bad("candidates", "--scene", "lab", "--object", path, culprit=(str(path), problem))


def test_spec_that_is_a_folder(bad, tmp_path):
    (tmp_path / "scene.json").mkdir()
    bad("candidates", "--scene", tmp_path / "scene.json", "--object", "lab_bar", culprit=(str(tmp_path / "scene.json"), "is a folder"))
    bad("candidates", "--scene", tmp_path, "--object", "lab_bar", culprit=(str(tmp_path), "is a folder"))


def test_spec_in_a_symlink_loop(bad, tmp_path):
    (tmp_path / "a.json").symlink_to(tmp_path / "b.json")
    (tmp_path / "b.json").symlink_to(tmp_path / "a.json")
    bad("label", "--scene", "lab", "--object", tmp_path / "a.json", culprit=(str(tmp_path / "a.json"), "cannot read"))


def test_unreadable_spec(bad, public_dir):
    path = write_spec(public_dir, OBJECT, "secret.json")
    path.chmod(0)
    with unprivileged():
        bad("candidates", "--scene", "lab", "--object", path, culprit=(str(path), "cannot read", "Permission denied"), watch=public_dir)


@pytest.mark.parametrize(
    "edit, culprit",
    [
        (lambda d: d.update(orientations=10**20), ("orientations", "at most 3600")),
        (lambda d: d.update(orientations=1e20), ("orientations", "expected an integer")),
        (lambda d: d.update(orientations=24.0), ("orientations", "expected an integer")),
        (lambda d: d["tables"][0].update(height=10**400), ("tables[0].height", "out of range")),
        (lambda d: d["parking"][0].__setitem__(0, 1e300), ("parking[0][0]", "out of range")),
    ],
)
def test_numbers_too_large(bad, tmp_path, edit, culprit):
    path = write_spec(tmp_path, edited(SCENE, edit), "scene.json")
    bad("candidates", "--scene", path, "--object", "lab_bar", culprit=(str(path), *culprit))


def wait_until_loaded(run: subprocess.Popen, library: str) -> None:
    """Until `run` has mapped the shared library `library` (it is importing it)."""
    while run.poll() is None and library not in Path(f"/proc/{run.pid}/maps").read_text():
        time.sleep(0.005)


LABELLING = ["label", "--scene", "eval", "--object", "asym_panel", "--labels-out"]
EXECUTING = ["execute", *LAB, "--pair", "0", "7"]


@pytest.mark.parametrize("command, moment", [(LABELLING, "_multiarray_umath"), (EXECUTING, "_ckdtree"), (LABELLING, 1.0), (LABELLING, 3.0)])
def test_ctrl_c_prints_one_line_and_exits_130(tmp_path, command, moment):
    """From the start-up on: while the console script imports numpy's compiled core (where a
    KeyboardInterrupt becomes an ImportError), while the simulator's imports bring in trimesh,
    which imports scipy.spatial inside an `except BaseException` (it swallowed the interrupt:
    the run went on), at 1 s and 3 s (loading, planning or labelling, which takes a minute)."""
    args = [*command, str(tmp_path / "labels.json")] if command is LABELLING else command
    # a user's terminal delivers Ctrl-C to a process that has the default SIGINT action; a
    # suite started in the background of a non-interactive shell would pass on SIG_IGN
    run = subprocess.Popen(
        [CLI, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    if isinstance(moment, str):
        wait_until_loaded(run, moment)
        assert run.poll() is None, f"cograsp {command[0]} never loaded {moment}"
    else:
        time.sleep(moment)
    run.send_signal(signal.SIGINT)
    _, err = run.communicate(timeout=300)  # the signal is handled when the running compiled kernel returns (seconds; more on a loaded machine)
    assert run.returncode == 130 and err.strip() == f"cograsp {command[0]}: interrupted", err
    assert listing(tmp_path) == []


def test_console_script_reports_bad_pair_in_one_line():
    run = subprocess.run([CLI, "execute", *LAB, "--pair", "-14", "7"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and run.stdout == ""
    expected = "cograsp execute: error: --pair: candidate index -14 out of range 0..13 (the scenario has 14 grasp candidates)"
    assert run.stderr.strip().splitlines() == [expected]


# ---------------------------------------------------------------- item 2: validation gaps, the right culprit
@pytest.mark.parametrize(
    "edit, culprit",
    [
        (
            lambda d: d["rooms"][1].update(polygon=[[8.5, 0.15], [12.0, 0.15], [12.0, 3.85], [8.5, 3.85]], centre=[10.0, 2.0]),
            ("rooms[1].polygon", "outside the bounds"),
        ),
        (lambda d: d.update(nmae="lab"), ("nmae", "unknown field", "did you mean 'name'")),
        (lambda d: d["tables"][0].update(hieght=0.3), ("tables[0].hieght", "did you mean 'height'")),
        (lambda d: d.update(parking=[[-0.2, 0.7, 0.0], [2.6, 0.7, 0.0]]), ("parking[0]", "outside the bounds")),
        (lambda d: d.update(parking=[[0.7, 0.7, 0.0]]), ("parking", "at least two robot poses")),
        (lambda d: d.update(parking=[[0.7, 0.7, 0.0], [2.6, 0.7, 0.0], [0.9, 0.8, 0.0]]), ("parking[2]", "overlaps parking[0]")),
        (lambda d: d["tables"][0].update(height=0.35), ("tables[0].height", "too tall", "lab_bar")),
    ],
)
def test_scene_validation_names_the_scene_field(bad, tmp_path, edit, culprit):
    path = write_spec(tmp_path, edited(SCENE, edit), "scene.json")
    bad("candidates", "--scene", path, "--object", "lab_bar", culprit=(str(path), *culprit))


@pytest.mark.parametrize(
    "edit, culprit",
    [
        (lambda d: d.update(nmae="bar"), ("nmae", "did you mean 'name'")),
        (lambda d: d["handles"][0].update(radus=0.015), ("handles[0].radus", "did you mean 'radius'")),
        (lambda d: d["handles"][2].update(radius=0.05), ("handles[2].radius", "open gripper")),
        (lambda d: d.update(thickness=5.0), ("thickness", "clear the floor")),
        (lambda d: d["handles"][1].update(height=0.9), ("handles[1].height", "above the floor")),
        (lambda d: d.update(polygon=[[0, 0], [0.3, 0], [0.6, 0]]), ("polygon", "zero area", "collinear")),
        (lambda d: d["handles"][3].update(position=[0.0, -0.0462]), ("handles[3].position", "stand on the panel", "1.2 mm outside")),
        (lambda d: d["handles"][6].update(position=[0.0, -0.001]), ("handles[6].position", "duplicates handles[3]")),
    ],
)
def test_object_validation_names_the_object_field(bad, tmp_path, edit, culprit):
    path = write_spec(tmp_path, edited(OBJECT, edit), "bar.json")
    bad("candidates", "--scene", "lab", "--object", path, culprit=(str(path), *culprit))


def test_handle_limit_of_3_cm_is_inclusive_on_every_edge(result, bad, tmp_path):
    square = {"polygon": [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]], "thickness": 0.02, "mass": 0.5}
    inside = [[0.27, 0.0], [-0.27, 0.0], [0.0, 0.17], [0.0, -0.17]]  # each exactly 3 cm in from one edge
    handles = [{"position": p, "radius": 0.015, "height": 0.1} for p in inside]
    ok = write_spec(tmp_path, {**square, "handles": handles}, "square.json")
    assert result("candidates", "--scene", "lab", "--object", ok)[0] == 0
    handles[2]["position"] = [0.0, 0.169]
    too_far = write_spec(tmp_path, {**square, "handles": handles}, "too_far.json")
    bad("candidates", "--scene", "lab", "--object", too_far, culprit=("handles[2].position", "3.1 cm", "at most 3 cm"))


def test_a_thousand_handles_are_an_object_like_any_other(result, tmp_path):
    """An object with over a thousand handles gets its answer like any other (packed this
    densely, they block each other's approach: none is a candidate). Generation was quadratic
    in the handles, 1000 took 81 s; benchmarks/candidate_speed.py times it against the count."""
    hx, hy, step = 1.0, 0.6, 0.0125  # a 2 x 1.2 m panel, 3 rows of thin handles along its edge
    grid = [(round(-hx + step * i, 4), round(-hy + step * j, 4)) for i in range(int(2 * hx / step) + 1) for j in range(int(2 * hy / step) + 1)]
    ring = [p for p in grid if min(hx - abs(p[0]), hy - abs(p[1])) < 0.03]
    obj = {
        "polygon": [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]],
        "thickness": 0.02,
        "mass": 0.9,
        "handles": [{"position": p, "radius": 0.002, "height": 0.1} for p in ring],
    }
    many = write_spec(tmp_path, obj, "many.json")
    code, out, err = result("candidates", "--scene", "lab", "--object", many)
    assert code == 0 and err == "" and "candidate" in out and len(ring) > 1000


# ---------------------------------------------------------------- item 3: results, not errors
@pytest.fixture
def low_table(tmp_path) -> Path:
    """A valid scene whose table is too low for the arm: no grasp candidate at all."""
    return write_spec(tmp_path, edited(SCENE, lambda d: d["tables"][0].update(height=0.03)), "low.json")


def test_no_candidate_is_a_result(result, bad, low_table, tmp_path):
    code, out, err = result("candidates", "--scene", low_table, "--object", "lab_bar")
    assert code == 0 and err == "" and out.startswith("no grasp candidate")
    code, out, _ = result("candidates", "--scene", low_table, "--object", "lab_bar", "--json")
    assert code == 0 and json.loads(out.splitlines()[-1])["m"] == 0
    code, out, _ = result("label", "--scene", low_table, "--object", "lab_bar")
    assert code == 0 and out.strip() == "no feasible pair: the scenario has no grasp candidates"
    labels = tmp_path / "labels.json"
    code, out, _ = result("label", "--scene", low_table, "--object", "lab_bar", "--json", "--labels-out", labels)
    summary = json.loads(out.splitlines()[-1])
    assert code == 0 and (summary["m"], summary["pairs"], summary["feasible"], summary["ms_per_pair"]) == (0, 0, 0, None)
    assert json.loads(labels.read_text())["S"] == []
    for command in ("plan", "execute"):
        bad(command, "--scene", low_table, "--object", "lab_bar", "--pair", 0, 1, culprit=("--pair", "0..-1", "no grasp candidates"))


def test_plan_names_a_swinging_pair_as_label_does(capsys):
    """The first pair of the lab bar that `label` counts as ok_swing, `plan` calls ok_swing
    too (not ok with swings true). This one plans: the pair is valid input."""
    from cograsp_ms.oracle import FeasibilityOracle
    from cograsp_ms.reasons import Reason
    from cograsp_ms.scenario import Scenario

    oracle = FeasibilityOracle(Scenario.load("lab", "lab_bar", 0, 0))
    pairs = ((i, j) for i in range(len(oracle.candidates)) for j in range(i + 1, len(oracle.candidates)))
    pair = next((p for p in pairs if oracle.plan(*p)[1] == Reason.OK_SWING), None)
    assert pair is not None, "the lab bar has no pair that needs a swing any more: pick another scenario"
    assert cli.main(["plan", *LAB, "--pair", *map(str, pair), "--json"]) == 0
    plan = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert (plan["feasible"], plan["swings"], plan["reason"]) == (True, True, "ok_swing"), plan


# ---------------------------------------------------------------- item 4: outputs
@pytest.fixture
def umask_027():
    old = os.umask(0o027)
    writing.umask.cache_clear()
    yield
    os.umask(old)
    writing.umask.cache_clear()


def test_outputs_follow_the_umask(result, low_table, tmp_path, umask_027):
    labels, plot = tmp_path / "labels.json", tmp_path / "plot.png"
    labels.write_text("{}")
    labels.chmod(0o644)
    assert result("label", "--scene", low_table, "--object", "lab_bar", "--labels-out", labels)[0] == 0
    assert result("candidates", *LAB, "--plot", plot)[0] == 0
    assert stat.S_IMODE(labels.stat().st_mode) == 0o640 and stat.S_IMODE(plot.stat().st_mode) == 0o640
    assert listing(tmp_path) == ["labels.json", "low.json", "plot.png"]


def test_json_output_has_null_not_nan(capsys, no_physics):
    """A pair on one handle is screened out and executes nothing: its measurements are NaN
    inside, null outside, and the output names the planner's reason."""
    code, out, _ = run_cli(capsys, "execute", *LAB, "--pair", 0, 0, "--json")
    summary = json.loads(out.splitlines()[-1], parse_constant=lambda name: pytest.fail(f"{name} in JSON output"))
    assert code == 1 and summary["reason"] == "plan_infeasible" and summary["max_slip_m"] is None
    assert summary["plan_reason"] == "same_handle"
    code, out, _ = run_cli(capsys, "execute", *LAB, "--pair", 0, 0)
    assert code == 1 and out.strip() == "pair (0, 0): plan_infeasible (same_handle)"


def test_temp_files_are_named_after_their_target_and_leftovers_removed(result, tmp_path):
    plot = tmp_path / "plot.png"
    with writing.atomic_output(plot) as tmp:
        assert Path(tmp).parent == tmp_path and Path(tmp).name.startswith(f".plot.png.tmp-{os.getpid()}-")
    dead, alive, other = (f".plot.png.tmp-{dead_pid()}-x1y2.png", f".plot.png.tmp-{os.getpid()}-a1b2.png", f".other.png.tmp-{dead_pid()}-c3d4.png")
    for name in (dead, alive, other):
        (tmp_path / name).write_bytes(b"")  # what a killed save_figure leaves: an empty PNG
    assert result("candidates", *LAB, "--plot", plot)[0] == 0
    # the killed run's leftover is gone; a live process's and another target's are not ours to remove
    assert listing(tmp_path) == sorted([alive, other, "plot.png"])


def test_stale_recording_folders_are_removed(tmp_path):
    target = tmp_path / "video.mp4"
    stale = tmp_path / f".video.mp4.recording-{dead_pid()}-abcd"
    live = tmp_path / f"{writing.staging_prefix(target, 'recording')}efgh"
    for folder in (stale, live):
        folder.mkdir()
        (folder / "frame.png").write_bytes(b"")
    writing.remove_stale(target, "recording")
    assert not stale.exists() and live.exists()


# ---------------------------------------------------------------- issue 28: one line, always
SMOKE_OUT = ["generate", "--split", "smoke", "--out", "{tmp}/out.h5"]


@pytest.mark.parametrize(
    "argv, culprit",
    [
        (SMOKE_OUT + ["--limit", "-1"], "cograsp generate: --limit: expected a positive integer, got '-1'"),
        (SMOKE_OUT + ["--limit", "0"], "--limit: expected a positive integer"),
        (SMOKE_OUT + ["--workers", "0"], "--workers: expected a positive integer, got '0'"),
        (SMOKE_OUT + ["--seed", "nan"], "--seed: expected an integer, got 'nan'"),
        (SMOKE_OUT + ["--seed", str(10**30)], "--seed: expected a seed in 0..4294967295"),
        (SMOKE_OUT + ["--seed", "-1"], "--seed: expected a seed"),
        (SMOKE_OUT + ["--map-size", "0"], "--map-size: expected a positive integer"),
        (SMOKE_OUT + ["--map-size", "100000"], "--map-size: expected a map size of at most 2048"),
        (SMOKE_OUT + ["--ray", "127.0.0.1:1"], "--ray 127.0.0.1:1: no Ray cluster answers there"),
        (SMOKE_OUT + ["--ray", "headnode"], "--ray headnode: expected HOST:PORT"),
        (SMOKE_OUT + ["--team-swing"], "--team-swing: only with --robots 3"),
        (["evaluate", "--split", "smoke", "--out", "{tmp}/e", "--ray", "127.0.0.1:1"], "--ray 127.0.0.1:1: no Ray cluster answers there"),
        (["demos", "--split", "smoke", "--out", "{tmp}/d", "--ray", "headnode"], "--ray headnode: expected HOST:PORT"),
        (["generate", "--split", "smoke"], "the following arguments are required: --out"),
        (["evaluate", "--split", "smoke", "--k", "0"], "--k: expected a positive integer, got '0'"),
        (["evaluate", "--split", "smoke", "--seed", "1e3"], "--seed: expected an integer, got '1e3'"),
        (["evaluate", "--split", "smoke", "--policy-timeout", "-5"], "--policy-timeout: expected a positive number"),
        (["evaluate", "--split", "smoke", "--policy", "builtins:exit"], "--policy builtins:exit: cannot make the policy (SystemExit"),
        (["plan", *LAB, "--pair", "0", "1.5"], "--pair: expected an integer, got '1.5'"),
        (["plan", *LAB, "--table", "x", "--pair", "0", "1"], "--table: expected an integer, got 'x'"),
        (["show", *LAB, "--yaw-rad", "inf", "--out", "{tmp}/a.png"], "--yaw-rad: expected a finite number, got 'inf'"),
        (["show", *LAB, "--yaw-rad", "nan", "--out", "{tmp}/a.png"], "--yaw-rad: expected a finite number"),
        (["demos", "--split", "smoke", "--out", "{tmp}/d", "--obs-mode", "bogus"], "--obs-mode: 'bogus' is not a ManiSkill observation mode"),
        (["demos", "--split", "smoke", "--out", "{tmp}/d", "--per-scenario", "0"], "--per-scenario: expected a positive integer"),
        (["replay", "{tmp}/x.h5", "--count", "-2"], "--count: expected a positive integer"),
        (["train", "--data", "x.h5", "--out", "{tmp}/r", "--epochs", "0"], "--epochs: expected a positive integer"),
        (["train", "--data", "x.h5", "--out", "{tmp}/r", "--protocol", "leaky"], "--protocol: invalid choice: 'leaky'"),
        (["train", "--data", "x.h5", "--out", "{tmp}/r", "--threads", "two"], "--threads: expected an integer, got 'two'"),
        (["pretrain-map", "--data", "x.h5", "--out", "{tmp}/e.pt", "--split-seed", "-3"], "--split-seed: expected a seed"),
        (["pretrain-map", "--data", "x.h5", "--out", "{tmp}/e.pt", "--map-size", "0"], "--map-size: expected a positive integer"),
        (["evaluate-model", "--data", "x.h5", "--model", "m.pt", "--split", "validation"], "--split: invalid choice: 'validation'"),
        (["evaluate-model", "--data", "x.h5", "--model", "m.pt", "--calibrate-by", "table"], "--calibrate-by: invalid choice"),
        (["dataset-info", "{tmp}"], "a folder, not a dataset file"),
        (["dataset-info", "{tmp}/missing.h5"], "missing.h5: not a readable CoGrasp-MS dataset (file not found)"),
        (["train", "--data", "x.h5", "--out", "{tmp}/r", "--lr", "-1"], "cograsp train: error: --lr: expected a positive number"),
        (["train", "--data", "x.h5", "--out", "{tmp}/r", "--batch-size", "0"], "--batch-size: expected an integer >= 1, got 0"),
        (["train", "--data", "x.h5", "--out", "{tmp}/r", "--tau", "x"], "--tau: expected a finite number, got 'x'"),
        (["train", "--data", "x.h5", "--out", "{tmp}/r", "--config", "{tmp}/none.json"], "none.json: file not found"),
        (["train", "--data", "x.h5", "--out", "{tmp}/r", "--config", "{tmp}"], "not a readable JSON file"),
        (["nonsense"], "cograsp: COMMAND: invalid choice: 'nonsense'"),
    ],
)
def test_every_refusal_is_one_line_naming_the_culprit(bad, tmp_path, argv, culprit):
    line = bad(*[a.replace("{tmp}", str(tmp_path)) for a in argv])
    assert culprit in line and "usage:" not in line


def test_hostile_foreign_and_mismatched_checkpoints_are_one_line(bad, tmp_path):
    import torch

    class Evil:
        def __reduce__(self):
            return (os.system, ("touch " + str(tmp_path / "ran"),))

    torch.save({"format": "cograsp-ce-checkpoint", "x": Evil()}, tmp_path / "evil.pt")
    shipped = torch.load(ASSET_DIR / "models" / "ce_train_quarter.pt", weights_only=True)
    shipped["model"] = dict(list(shipped["model"].items())[:-2])
    torch.save(shipped, tmp_path / "cut.pt")
    (tmp_path / "text.pt").write_text("not a checkpoint")
    for name, says in (
        ("evil.pt", "pickled Python objects beyond tensors"),
        ("text.pt", "not a torch file"),
        ("cut.pt", "its weights do not fit this code's CE model (Error(s) in loading state_dict for CEModel:"),
    ):
        line = bad("evaluate-model", "--data", "x.h5", "--model", tmp_path / name, watch=tmp_path)
        assert says in line and line.rstrip().endswith((".", ")")), line
    assert not (tmp_path / "ran").exists()


def test_generate_over_a_file_with_only_the_format_attribute_is_one_line(bad, tmp_path):
    import h5py

    with h5py.File(tmp_path / "bare.h5", "w") as f:
        f.attrs["format"] = "cograsp-ms-dataset"
    line = bad("generate", "--split", "smoke", "--out", tmp_path / "bare.h5", watch=tmp_path)
    assert "bare.h5: damaged dataset: no 'content_sha256' attribute; use --overwrite to replace it" in line
    line = bad("dataset-info", tmp_path / "bare.h5", watch=tmp_path)
    assert "--overwrite" not in line and "damaged dataset" in line


def test_evaluations_refuse_scenarios_the_model_learnt_from(bad, tmp_path):
    """The test part of a `paper`-protocol checkpoint holds twins of its training scenarios,
    and the quarter model's record names all of `train`: `evaluate` and `evaluate-teams`
    refuse them in one line, before any planning or physics, naming the split, the count and
    the model; `--include-seen` is the way to score them anyway."""
    models = ASSET_DIR / "models"
    bad(
        "evaluate",
        "--split",
        "train_test",
        "--model",
        models / "ce_train.pt",
        "--out",
        tmp_path / "e",
        culprit=("train_test", "58 of its 58", "ce_train.pt", "--include-seen"),
    )
    bad(
        "evaluate-teams",
        "--split",
        "train_quarter_test",
        "--model",
        models / "ce_train_quarter.pt",
        "--out",
        tmp_path / "t",
        culprit=("14 of its 14", "ce_train_quarter.pt"),
    )
