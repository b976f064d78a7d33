"""Pair policies, the evaluation protocol, the episodes file and `cograsp evaluate`."""

import json
from types import SimpleNamespace

import cv2
import pytest

from cograsp_ms.cli import main
from cograsp_ms.errors import InputError
from cograsp_ms.evaluation.episodes import EpisodeStore, read_episodes
from cograsp_ms.evaluation.protocol import EXECUTION_FIELDS, run_episode
from cograsp_ms.policies.pair_policies import BruteForcePolicy, CEPolicy, PairQuery, RandomPolicy, ScreenedCEPolicy, load_policy


class FirstFeasible:
    """A user's policy, given as MODULE:CLASS: the first pair the planner can plan."""

    name = "first_feasible"

    def order(self, query):
        return (p for p in query.pairs() if query.plan(*p)[0] is not None)


class FakePlanner:
    """Pairs whose index sum is odd are plannable."""

    def __init__(self):
        self.calls, self.screened = 0, []

    def screen(self, i, j):
        """Candidate 0 cannot carry the object alone."""
        self.screened.append((i, j))
        return "single_robot_blocked" if 0 in (i, j) else None

    def plan(self, i, j):
        self.calls += 1
        plan = SimpleNamespace(swings=False, swapped=lambda: "swapped") if (i + j) % 2 else None
        return plan, ("ok" if plan else "no_path")


def query(m=6, seed=(0, 0)):
    candidates = [SimpleNamespace(handle=k // 2) for k in range(m)]  # two candidates per handle
    return PairQuery(None, candidates, list(seed), lambda: None, FakePlanner())


def test_random_policy_is_seeded_and_draws_each_eligible_pair_once():
    a, b, c = (RandomPolicy().order(query(seed=s)) for s in ((0, 1), (0, 1), (0, 2)))
    assert a == b != c
    assert sorted(a) == query().pairs() and all(i // 2 != j // 2 for i, j in a)  # no same-handle pair


def test_query_plans_each_unordered_pair_once():
    q = query()
    assert q.plan(1, 2)[0].swings is False and q.plan(2, 1)[0] == "swapped"
    assert q.planner_calls == 1 and q._planner.calls == 1


def test_screened_ce_policy_walks_the_ce_ranking_lazily_and_drops_the_screened_pairs(monkeypatch):
    ranking = [(0, 3), (2, 5), (4, 0), (1, 4), (3, 5)]
    monkeypatch.setattr(CEPolicy, "__init__", lambda self, model=None: None)
    monkeypatch.setattr(CEPolicy, "order", lambda self, query: ranking)
    q = query()
    pairs = ScreenedCEPolicy().order(q)
    assert next(pairs) == (2, 5) and q._planner.screened == [(0, 3), (2, 5)]  # nothing screened beyond what was read
    assert list(pairs) == [(1, 4), (3, 5)] and q._planner.calls == 0  # screening plans nothing


def test_protocol_stops_at_first_physical_success_and_counts_planner_calls():
    outcomes = iter([False, True])  # the first planned pair slips, the second carries

    def execute(i, j, plan):
        ok = next(outcomes)
        result = SimpleNamespace(
            success=ok,
            reason="ok" if ok else "grasp_slip",
            wall_seconds=1.0,
            to_json=lambda: dict.fromkeys(EXECUTION_FIELDS),
        )
        return result, None

    episode = run_episode(query(), BruteForcePolicy(), attempts=100, execute=execute)
    # index order without same-handle pairs: (0,2) infeasible, (0,3) slips, (0,4) infeasible, (0,5) carries
    assert [a["pair"] for a in episode["attempts"]] == [[0, 2], [0, 3], [0, 4], [0, 5]]
    assert [a["reason"] for a in episode["attempts"]] == ["plan_infeasible", "grasp_slip", "plan_infeasible", "ok"]
    assert episode["attempts"][0]["planned"] == "no_path"
    assert episode["first_success"] == 4 and episode["planner_calls_to_success"] == 4
    assert episode["seconds_to_success"] >= 2.0  # two executions of a second each


class Scripted:
    """A user's policy that returns (or raises) whatever it was given."""

    name = "scripted"

    def __init__(self, result=None, sleep=0.0):
        self.result, self.sleep = result, sleep

    def order(self, query):
        import time

        time.sleep(self.sleep)
        if isinstance(self.result, BaseException):
            raise self.result
        return self.result


def _never_executed(i, j, plan):
    raise AssertionError("a policy error must end the episode before any execution")


@pytest.mark.parametrize(
    "result, says",
    [
        (RuntimeError("boom"), "RuntimeError: boom"),
        (SystemExit(3), "SystemExit: 3"),
        (KeyboardInterrupt(), "KeyboardInterrupt"),
        ([(0, 999)], "not two different candidates of 0..5"),
        ([(0, 0)], "not two different candidates"),
        ([("a", "b")], "two integer candidate indices"),
        ([(0, 1, 2)], "two integer candidate indices"),
        ([None], "got None"),
        (None, "TypeError"),
        (7, "TypeError"),
        ([(0.5, 1.9)], "two integer candidate indices"),
        ([(True, 3)], "two integer"),
    ],
)
def test_whatever_a_policy_does_wrong_is_recorded_as_its_policy_error(result, says):
    episode = run_episode(query(), Scripted(result), attempts=3, execute=_never_executed)
    assert episode["success"] is False and episode["attempts"] == [] and says in episode["policy_error"]
    assert episode["policy_error"].startswith("policy scripted:") and "\n" not in episode["policy_error"]


def test_a_policy_over_its_time_limit_is_stopped_and_a_numpy_pair_is_fine():
    import numpy as np

    episode = run_episode(query(), Scripted([(0, 2)], sleep=5.0), attempts=1, execute=_never_executed, timeout=0.3)
    assert "took longer than its time limit" in episode["policy_error"] and episode["seconds"] < 1.0
    fine = run_episode(query(), Scripted([(np.int64(0), np.int32(2))]), attempts=1, execute=_never_executed, timeout=5)
    assert fine["policy_error"] is None and fine["attempts"][0]["pair"] == [0, 2]  # (0, 2) is not plannable: never executed


def test_a_real_ctrl_c_inside_a_policy_still_ends_the_run(monkeypatch):
    from cograsp_ms import interrupts

    monkeypatch.setattr(interrupts, "_received", True)
    with pytest.raises(KeyboardInterrupt):
        run_episode(query(), Scripted(KeyboardInterrupt()), attempts=1, execute=_never_executed)


class Misbehaving:
    """Raises in the split's first scenario, returns an out-of-range pair in the second."""

    name = "misbehaving"

    def order(self, query):
        if query.seed[1] == 0:
            raise ValueError("cannot rank this one")
        return [(0, 10**6)]


def test_policy_errors_are_recorded_and_counted_while_the_other_policies_complete(tmp_path, capsys):
    args = [
        "evaluate",
        "--split",
        "smoke",
        "--limit",
        "2",
        "--k",
        "1",
        "--policy",
        "test_evaluation:Misbehaving",
        "--baselines",
        "random",
        "--out",
        str(tmp_path),
        "--json",
    ]
    assert main(args) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    errors = result["policy_errors"]["misbehaving"]
    assert [e["scenario"] for e in errors] == ["lab/lab_bar/t0/y0of24", "lab/lab_bar/t0/y6of24"]
    assert "ValueError: cannot rank this one" in errors[0]["error"] and "not two different candidates" in errors[1]["error"]
    assert result["policies"]["misbehaving"]["intervals"]["top1"] == {"rate": 0.0, "k": 0, "n": 2, "ci95": [0.0, pytest.approx(0.6576, abs=1e-4)]}
    episodes = read_episodes(tmp_path / "episodes.jsonl")[1]
    random = [e for e in episodes if e["policy"] == "random"]
    assert len(random) == 2 and all(e["policy_error"] is None for e in random) and random[0]["success"]
    assert "Policy misbehaving failed in 2 scenario(s)" in (tmp_path / "report.md").read_text()


def test_episode_store_resumes_after_a_cut_line_and_refuses_other_settings(tmp_path):
    path = tmp_path / "episodes.jsonl"
    store = EpisodeStore(path, {"seed": 0}, {"git_commit": None})
    store.append({"index": 0, "policy": "ce"})
    with open(path, "a") as f:
        f.write('{"index": 1, "poli')  # killed mid-line
    store = EpisodeStore(path, {"seed": 0}, {})
    assert store.done == {(0, "ce")}
    store.append({"index": 1, "policy": "ce"})
    assert [e["index"] for e in read_episodes(path)[1]] == [0, 1]
    with pytest.raises(InputError, match="other settings"):
        EpisodeStore(path, {"seed": 1}, {})


@pytest.mark.parametrize("spec", ["no_such_module:Policy", "builtins:exit"])
def test_bad_policy_exits_2_before_work(capsys, spec):
    assert main(["evaluate", "--split", "smoke", "--policy", spec, "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"--policy {spec}" in err[0]
    with pytest.raises(InputError, match="--baselines"):
        load_policy("random:", flag="--baselines")


def test_user_policy_evaluates_a_tiny_split_in_physics_and_resumes(tmp_path, capsys):
    args = [
        "evaluate",
        "--split",
        "smoke",
        "--limit",
        "1",
        "--k",
        "1",
        "--policy",
        "test_evaluation:FirstFeasible",
        "--baselines",
        "--out",
        str(tmp_path),
        "--videos",
        str(tmp_path / "videos"),
        "--video-size",
        "320x192",
        "--video-fps",
        "5",
        "--json",
    ]
    assert main(args) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["policy"] == "first_feasible" and result["episodes"] == 1
    assert result["top1"] == 1.0 and result["agreement"] == {"executed": 1, "succeeded": 1, "rate": 1.0, "disagreements": []}
    header, episodes, _ = read_episodes(tmp_path / "episodes.jsonl")
    assert header["settings"]["split"] == "smoke" and header["provenance"]["git_commit"]
    assert episodes[0]["attempts"][0]["reason"] == "ok" and episodes[0]["planner_calls"] >= 1
    assert (tmp_path / "report.md").is_file() and (tmp_path / "success_by_group.png").is_file()
    video = episodes[0]["attempts"][0]["video"]
    capture = cv2.VideoCapture(video)
    assert (capture.get(cv2.CAP_PROP_FRAME_WIDTH), capture.get(cv2.CAP_PROP_FRAME_HEIGHT)) == (320, 192)
    assert capture.get(cv2.CAP_PROP_FRAME_COUNT) > 100 and capture.get(cv2.CAP_PROP_FPS) == 5
    assert "(videos/0000_lab_lab_bar_t0_y0of24_pair" in (tmp_path / "report.md").read_text()
    assert main(args) == 0  # everything on file: nothing is run again, the report is rebuilt
    assert len(read_episodes(tmp_path / "episodes.jsonl")[1]) == 1


def test_policies_and_protocol_import_without_torch_or_the_simulator():
    import subprocess
    import sys

    code = (
        "import sys, cograsp_ms.policies.pair_policies, cograsp_ms.evaluation.protocol;"
        "print([m for m in ('torch', 'sapien', 'mani_skill') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "[]", out.stderr[-2000:]


def test_video_inset_maps_world_to_the_map_image_and_sizes_parse():
    from cograsp_ms.video import parse_size, to_pixels

    # image up = world +x, image right = world -y (the map camera's convention)
    assert to_pixels([[5.0, 0.0], [0.0, 5.0], [0.0, 0.0]], (0.0, 0.0, 10.0), 100).tolist() == [[50, 0], [0, 50], [50, 50]]
    assert parse_size("1280x720") == (1280, 720)
    for bad in ("1280", "1280x721", "32x32"):
        with pytest.raises(ValueError):
            parse_size(bad)


def test_evaluate_radial_plans_with_the_radial_modes_and_keeps_its_episodes_apart(monkeypatch):
    """`evaluate --radial`: the policies' planner has the radial modes, and the episodes
    file's header names them, so episodes planned without them are not pooled with these
    (a header without them stays what older files hold)."""
    from dataclasses import replace

    from cograsp_ms import oracle
    from cograsp_ms.dataset.splits import load_split
    from cograsp_ms.evaluation.run import EvaluationSettings, evaluate_scenario
    from cograsp_ms.planning.planner import FAST, RADIAL

    configs = []

    class Planned(Exception):
        pass

    def spy(self, scenario, config=FAST, candidates=None):
        configs.append(config)
        raise Planned

    monkeypatch.setattr(oracle.FeasibilityOracle, "__init__", spy)
    split = load_split("smoke")
    radial = EvaluationSettings(policies=("random",), model="unused.pt", radial=True)
    for settings in (radial, replace(radial, radial=False)):
        with pytest.raises(Planned):
            evaluate_scenario(0, split.scenarios[0], settings, ["random"])
    assert configs == [RADIAL, FAST]
    assert radial.comparable(split)["radial"] is True and "radial" not in replace(radial, radial=False).comparable(split)
