"""Procedural scenes and objects (`cograsp procedural`): deterministic by seed, valid,
and traversable: every written scene has a pair the planner plans and verifies."""

import json

import pytest

from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.cli import main
from cograsp_ms.dataset.splits import load_split
from cograsp_ms.planning.planner import TransportPlanner
from cograsp_ms.procedural.floor_plans import FAMILIES, OBJECT_RADIUS, floor_plan
from cograsp_ms.procedural.objects import SHAPES, random_object
from cograsp_ms.scenario import Scenario
from cograsp_ms.specs import load_object, load_scene


def _written(tmp_path, name, spec):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(spec))
    return path


@pytest.mark.parametrize("family", FAMILIES)
def test_every_family_draws_valid_scenes_the_same_for_the_same_seed(tmp_path, family):
    for k in range(8):
        spec = floor_plan(family, f"{family}_{k}", [3, k])
        assert spec == floor_plan(family, f"{family}_{k}", [3, k])
        scene = load_scene(_written(tmp_path, f"{family}_{k}", spec))
        assert {r.side for r in scene.rooms} == {"start", "goal"} and scene.tables
    assert floor_plan(family, "a", [3, 0]) != floor_plan(family, "a", [4, 0])


def test_every_shape_draws_valid_objects_that_turn_on_any_table(tmp_path):
    for k in range(3 * len(SHAPES)):
        shape = SHAPES[k % len(SHAPES)]
        spec = random_object(shape, f"{shape}_{k}", [3, k])
        assert spec == random_object(shape, f"{shape}_{k}", [3, k])
        obj = load_object(_written(tmp_path, f"{shape}_{k}", spec))
        reach = max(max(abs(complex(*p)) for p in obj.polygon), max(abs(complex(*h.position)) + h.radius for h in obj.handles))
        assert len(obj.handles) >= 2 and reach <= OBJECT_RADIUS


def test_procedural_writes_the_same_split_twice_and_each_scene_plans_a_verified_pair(tmp_path, capsys):
    args = ["procedural", "--scenes", "2", "--objects", "2", "--seed", "7", "--families", "multi_door", "--yaws", "1", "--json"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    first = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    second = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert first["split_sha256"] == second["split_sha256"]
    for sub in ("scenes", "objects"):
        names = sorted(p.name for p in (tmp_path / "a" / sub).iterdir())
        assert len(names) == 2 and names == sorted(p.name for p in (tmp_path / "b" / sub).iterdir())
        assert all((tmp_path / "a" / sub / n).read_bytes() == (tmp_path / "b" / sub / n).read_bytes() for n in names)
    split = load_split(tmp_path / "a" / "split.json")
    assert split.sha256 == first["split_sha256"] and len(split.scenarios) == first["scenarios"]
    recorded = json.loads((tmp_path / "a" / "split.json").read_text())["generator"]
    assert recorded["version"] >= 1 and recorded["seed"] == 7 and recorded["families"] == ["multi_door"]
    for witness in first["scenes"]:  # the planner, asked again, plans and verifies the witness pair
        scenario = Scenario.load(str(tmp_path / "a" / "scenes" / f"{witness['scene']}.json"), "long_bar", witness["table"], 0)
        plan, reason = TransportPlanner(scenario, grasp_candidates(scenario)).plan(*witness["pair"])
        assert plan is not None and reason.feasible and plan.verify(scenario).ok


def test_procedural_refuses_bad_input_in_one_line_and_writes_nothing(tmp_path, capsys):
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "keep.txt").write_text("mine")
    for args, says in (
        (["--families", "maze"], "--families"),
        (["--check-object", "no_such_object"], "no_such_object"),
        (["--out", str(taken)], "not an empty folder"),
    ):
        try:
            code = main(["procedural", "--scenes", "1", "--objects", "1", "--out", str(tmp_path / "new"), *args])
        except SystemExit as stop:  # argparse's refusals
            code = stop.code
        err = capsys.readouterr().err
        assert code == 2 and says in err and len(err.strip().splitlines()) <= 2 and "Traceback" not in err
    assert not (tmp_path / "new").exists() and [p.name for p in taken.iterdir()] == ["keep.txt"]
