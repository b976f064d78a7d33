"""Teams of three robots: the statics of three grasps, the planner's triples, and a carry
in full physics of an object no pair can hold."""

import itertools
import json
from dataclasses import replace

import numpy as np
import pytest
from conftest import assert_held_only_by_friction, assert_succeeded_on_plan, closing
from trajectory_check import check_trajectory_file

from cograsp_ms import cli
from cograsp_ms.execution import make_env
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.paths import ASSET_DIR
from cograsp_ms.planning.formation import relative_pose
from cograsp_ms.planning.planner import FAST
from cograsp_ms.planning.statics import MOMENT_LIMIT, can_hold, can_hold_team, centre_of_mass, hold_loads, team_loads
from cograsp_ms.planning.trajectory import timed
from cograsp_ms.policies.transport_executor import TransportExecutor
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario
from cograsp_ms.specs import load_object


def first_feasible_triple(oracle, seed=0):
    rng = np.random.default_rng(seed)
    m = len(oracle.candidates)
    for _ in range(500):
        ids = tuple(int(v) for v in rng.choice(m, size=3, replace=False))
        if oracle.plan(*ids)[0] is not None:
            return ids
    raise AssertionError("no feasible triple found")


def carried(scenario, oracle, ids):
    """The team's plan executed in full physics, the tray held only by friction at the start."""
    cands = [oracle.candidates[k] for k in ids]
    plan, _ = oracle.plan(*ids)
    with closing(make_env(scenario, [c.base_pose for c in cands], render=False)) as env:
        env.reset(seed=0)
        assert_held_only_by_friction(env, env.unwrapped.object)
        return TransportExecutor(env, timed(plan), tuple(c.handle for c in cands)).run()


@pytest.fixture(scope="module")
def tray():
    scenario = Scenario.load("hall", "heavy_tray", 0, 0)
    return scenario, FeasibilityOracle(scenario)


SWINGING = (19, 38, 2)
"""A triple of the tray through hall_door (table 0, yaw 0) with no rigid path: candidate 2's
base, robot 2's, must swing about its handle at the door (the search flexes two robots,
and its first try keeps robot 2 rigid)."""


@pytest.fixture(scope="module")
def tray_at_the_door():
    scenario = Scenario.load("hall_door", "heavy_tray", 0, 0)
    return scenario, FeasibilityOracle(scenario, replace(FAST, team_swing=True))


def test_no_pair_holds_the_heavy_objects_and_three_grasps_do():
    """The tray's handles sit in three clusters: the line through any two passes too far from
    its centre for two grippers to resist the moment, whatever the payload. The beam's every
    pair fails only on the payload (1.4 kg on two 0.5 kg arms)."""
    tray, beam = load_object("heavy_tray"), load_object("heavy_beam")
    assert tray.robots_needed == beam.robots_needed == 3
    for obj in (tray, beam):
        handles = range(len(obj.handles))
        assert not any(can_hold(obj, a, b) for a, b in itertools.combinations(handles, 2))
        assert any(can_hold_team(obj, t) for t in itertools.combinations(handles, 3))
    assert min(hold_loads(tray, a, b)[0] for a, b in itertools.combinations(range(9), 2)) > MOMENT_LIMIT
    assert min(hold_loads(beam, a, b)[0] for a, b in itertools.combinations(range(12), 2)) <= MOMENT_LIMIT
    light = load_object("rect_panel")  # within two arms' payload, the pair rule is unchanged
    assert all(can_hold(light, a, b) == can_hold_team(light, (a, b)) for a, b in itertools.combinations(range(10), 2))


def test_three_grasps_around_the_centre_carry_the_weight_by_vertical_forces_alone():
    tray = load_object("heavy_tray")
    com, weight = centre_of_mass(tray), tray.mass * 9.81
    around = (1, 4, 7)  # one handle of each cluster: the centre inside their triangle
    moment, force = team_loads(tray, around)
    assert moment < 1e-9 and weight / 3 - 1e-9 <= force < weight / 2
    assert np.allclose(com, 0.0, atol=1e-9)
    in_a_line = load_object("heavy_beam")  # handles 0, 1, 2 along one edge: the across moment is left, shared by three
    moment, _ = team_loads(in_a_line, (0, 1, 2))
    assert moment == pytest.approx(in_a_line.mass * 9.81 * 0.08 / 3)


def test_a_planned_triple_is_a_verified_rigid_formation_of_three(tray):
    scenario, oracle = tray
    ids = first_feasible_triple(oracle)
    plan, reason = oracle.plan(*ids)
    assert reason == Reason.OK and plan.pair == ids and plan.path.control.shape[-1] == 3 + 2 * 3 and not plan.flexes
    check = plan.verify(scenario)
    assert check.ok and check.reach_min_m == pytest.approx(0.55) and check.reach_max_m == pytest.approx(0.55)
    trajectory = timed(plan)
    assert trajectory.robots.shape[1:] == (3, 3)
    assert np.linalg.norm(trajectory.object[-1, :2] - scenario.goal) <= 0.1
    # the screen refuses a team that shares a handle, and one whose bases overlap
    i, j, k = ids
    same = next(n for n, c in enumerate(oracle.candidates) if c.handle == oracle.candidates[i].handle and n != i)
    assert oracle.plan(i, same, k) == (None, Reason.SAME_HANDLE)


def test_with_team_swing_a_triple_no_rigid_formation_carries_swings_a_base_and_keeps_its_order(tray_at_the_door):
    scenario, swinging = tray_at_the_door
    assert FeasibilityOracle(scenario).plan(*SWINGING) == (None, Reason.NO_PATH)
    plan, reason = swinging.plan(*SWINGING)
    assert reason == Reason.OK_SWING and plan.pair == SWINGING
    starts = [relative_pose(np.array(scenario.start_pose), swinging.candidates[k].base_pose) for k in SWINGING]
    assert np.allclose(plan.offsets, starts)  # robot k is still candidate SWINGING[k], flexing where the search flexed it
    swing = np.abs(plan.path.control[..., 3:6]).max(axis=(0, 1))
    assert swing[2] == pytest.approx(np.radians(30)) and np.count_nonzero(swing) <= 2
    assert plan.verify(scenario).ok  # every base against the others, the walls and the tables, independently
    reordered = plan.reordered([2, 0, 1])
    s = plan.sample()
    assert reordered.pair == (2, 19, 38) and np.allclose(reordered.poses(s)[1], plan.poses(s)[1][:, [2, 0, 1]])


def test_cograsp_plan_writes_a_triple_trajectory_an_independent_check_passes(tray, tmp_path, capsys):
    _, oracle = tray
    ids = [str(k) for k in first_feasible_triple(oracle)]
    trajectory = tmp_path / "trajectory.json"
    args = ["plan", "--scene", "hall", "--object", "heavy_tray", "--triple", *ids, "--trajectory-out", str(trajectory)]
    assert cli.main(args) == 0
    assert capsys.readouterr().out.startswith(f"triple ({', '.join(ids)}) ok:")
    written = json.loads(trajectory.read_text())
    assert written["provenance"]["pair"] == [int(k) for k in ids] and len(written["robots"][0]) == 3
    assert check_trajectory_file(trajectory, ASSET_DIR / "scenes" / "hall.json", ASSET_DIR / "objects" / "heavy_tray.json") == []


def test_a_pair_of_an_object_that_needs_three_robots_is_told_so(capsys):
    assert cli.main(["plan", "--scene", "hall", "--object", "heavy_beam", "--pair", "1", "50"]) == 0
    assert capsys.readouterr().out.strip() == "pair (1, 50) is infeasible: grasps_cannot_hold (heavy_beam, 1.4 kg, needs 3 robots: give --triple)"


@pytest.mark.slow
def test_three_robots_carry_the_tray_no_pair_can_hold(tray):
    """Three friction grasps lift the 1.3 kg tray, carry it through the hall's opening and
    set it down at the goal; nothing but friction holds it (every carry step checks that
    each gripper still grasps its handle: `grasped_by_k`)."""
    scenario, oracle = tray
    result = carried(scenario, oracle, first_feasible_triple(oracle))
    assert_succeeded_on_plan(result, phases={"lift", "carry", "lower"})
    assert 0.35 <= result.reach_min_m and result.reach_max_m <= 0.70


@pytest.mark.slow
def test_three_robots_carry_the_tray_through_the_door_one_base_swinging(tray_at_the_door):
    """The swinging triple in full physics: the arm of the swinging base keeps its gripper on
    its handle by IK while the base swings about it, and friction alone holds the tray."""
    result = carried(*tray_at_the_door, SWINGING)
    assert_succeeded_on_plan(result, phases={"lift", "carry", "swing", "lower"})
    assert 0.35 <= result.reach_min_m and result.reach_max_m <= 0.70
