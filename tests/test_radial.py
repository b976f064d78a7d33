"""The radial refinement of the formation: a base moves along the line to its handle (in to
0.43 m, out to 0.67 m) while it carries, its arm following by IK."""

import json
import math

import numpy as np
import pytest
import shapely
from conftest import assert_succeeded_on_plan
from trajectory_check import check_trajectory_file

from cograsp_ms import cli, robot_model
from cograsp_ms.execution import execute_pair
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.paths import ASSET_DIR
from cograsp_ms.planning.bezier import BezierPath
from cograsp_ms.planning.plan import Plan
from cograsp_ms.planning.planner import FAST, RADIAL
from cograsp_ms.planning.swing import ModeChain, arm_follows, compatible_modes, usable_modes
from cograsp_ms.planning.timing import FormationGeometricPath, time_parameterise
from cograsp_ms.planning.trajectory import timed
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario


def _plan(rho_path: np.ndarray, beta_path: np.ndarray) -> Plan:
    """Two bases facing their handles at the ends of a 1 m bar, 0.55 m out, the object
    turning and moving while base 0 swings and base 1 moves along its arm."""
    anchors = np.array([[0.5, 0.0], [-0.5, 0.0]])
    offsets = np.array([[1.05, 0.0, math.pi], [-1.05, 0.0, 0.0]])
    waypoints = np.zeros((len(rho_path), 7))
    waypoints[:, 0] = np.linspace(0.0, 2.0, len(rho_path))
    waypoints[:, 2] = np.linspace(0.0, 0.8, len(rho_path))
    waypoints[:, 3], waypoints[:, 6] = beta_path, rho_path
    control = np.stack([waypoints[:-1], (2 * waypoints[:-1] + waypoints[1:]) / 3, (waypoints[:-1] + 2 * waypoints[1:]) / 3, waypoints[1:]], axis=1)
    return Plan((0, 1), BezierPath(control), offsets, anchors)


def test_a_radial_move_keeps_the_base_facing_its_handle_at_the_arms_length_plus_the_move():
    plan = _plan(np.array([0.0, -0.12, -0.12, 0.12, 0.0]), np.array([0.0, 0.3, 0.0, -0.3, 0.0]))
    s = np.linspace(0.0, plan.path.segments, 301)
    q = plan.path(s)
    obj, bases = plan.poses(s)
    for k in range(2):
        handle = obj[:, :2] + np.stack([np.cos(obj[:, 2]), np.sin(obj[:, 2])], axis=1) * plan.grasp_local[k, 0]
        to_handle = handle - bases[:, k, :2]
        assert np.allclose(np.linalg.norm(to_handle, axis=1), 0.55 + q[:, 5 + k])
        bearing = np.arctan2(to_handle[:, 1], to_handle[:, 0]) - bases[:, k, 2]
        assert np.allclose(np.angle(np.exp(1j * bearing)), 0.0, atol=1e-9)  # straight ahead
    assert plan.flexes and plan.swings and not _plan(np.array([0.0, -0.1, 0.0]), np.zeros(3)).swings


def test_topp_ra_sees_the_true_derivatives_of_a_radial_move_and_the_sampling_follows_it():
    plan = _plan(np.array([0.0, -0.12, 0.12, 0.0]), np.array([0.0, 0.2, -0.2, 0.0]))
    geometric, s, h = FormationGeometricPath(plan), np.linspace(0.01, plan.path.segments - 0.01, 400), 1e-5
    assert np.allclose(geometric(s), np.concatenate([b for b in plan.poses(s)[1].transpose(1, 0, 2)], axis=1))
    assert np.allclose(geometric(s, 1), (geometric(s + h) - geometric(s - h)) / (2 * h), atol=1e-4)
    assert np.allclose(geometric(s, 2), (geometric(s + h, 1) - geometric(s - h, 1)) / (2 * h), atol=1e-3)
    # the dense samples keep every base within 1 cm of its last place, radial moves included
    # (also where the object stands still and only a base moves)
    still = _plan(np.array([0.0, -0.12, 0.12, 0.0]), np.zeros(4))
    still.path.control[..., :3] = 0.0
    for p in (plan, still):
        _, bases = p.poses(p.sample())
        assert np.linalg.norm(np.diff(bases[..., :2], axis=0), axis=2).max() <= 0.01
    gridpoints, times, _ = time_parameterise(plan)
    assert times[-1] > 0 and np.all(np.diff(times) >= 0)


def test_the_radial_chain_steps_in_and_out_within_the_reach_annulus():
    chain = ModeChain.radial(RADIAL.radial_m)
    assert chain.rhos.tolist() == [-0.12, 0.0, 0.12] and chain.rest == 1 and not chain.betas.any()
    assert np.allclose(chain.costs(20.0), [2.4, 2.4])  # w_F times the metres moved on the object
    radii = robot_model.GRASP_RADIUS + chain.rhos
    assert robot_model.REACH_MIN < radii.min() <= 0.45 and 0.62 <= radii.max() < robot_model.REACH_MAX
    assert all(arm_follows(0.0, float(rho)) for rho in chain.rhos)
    assert not arm_follows(0.0, robot_model.REACH_MAX - robot_model.GRASP_RADIUS + 0.1)  # beyond the arm
    # a base coming in against the object it carries is unusable; out is free
    outline = shapely.box(-0.5, -0.2, 0.5, 0.2)
    usable = usable_modes(outline, np.array([1.05 + 0.03, 0.0, math.pi]), np.array([0.53, 0.0]), ModeChain.radial((-0.3, 0.12)))
    assert usable.tolist() == [False, True, True]
    allowed = compatible_modes([np.array([1.05, 0.0, math.pi]), np.array([-1.05, 0.0, 0.0])], [np.array([0.5, 0.0]), np.array([-0.5, 0.0])], chain)
    assert allowed.all()


@pytest.fixture(scope="module")
def dead_end():
    """The dead_end scene: a 0.8 m corridor ending 1.08 m past its goal, where a bar carried
    by its two end handles arrives only if the leading base comes in towards its handle."""
    scenario = Scenario.load("dead_end", "lab_bar", 0, 0)
    return scenario, FeasibilityOracle(scenario, RADIAL)


@pytest.fixture(scope="module")
def radial_pair(dead_end):
    """(i, j, plan): the first end-handle pair of the dead end that the radial refinement
    plans, after checking that without it none of those pairs gets there."""
    scenario, radial = dead_end
    fast = FeasibilityOracle(scenario, FAST, radial.candidates)
    ends = [[k for k, c in enumerate(radial.candidates) if c.handle == h] for h in (0, 1)]
    assert all(fast.plan(i, j)[1] == Reason.NO_PATH for i in ends[0][:2] for j in ends[1])
    return next((i, j, p) for j in ends[1] for i in ends[0][:1] for p, r in [radial.plan(i, j)] if r == Reason.OK_RADIAL)


def test_cograsp_plan_takes_the_radial_refinement_only_with_radial(radial_pair, capsys):
    i, j, _ = radial_pair
    argv = ["plan", "--scene", "dead_end", "--object", "lab_bar", "--table", "0", "--yaw", "0", "--pair", str(i), str(j), "--json"]
    runs = {}
    for flag in ([], ["--radial"]):
        assert cli.main(argv + flag) == 0
        runs[bool(flag)] = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (runs[False]["feasible"], runs[False]["reason"]) == (False, "no_path")
    assert (runs[True]["feasible"], runs[True]["reason"], runs[True]["flexes"], runs[True]["swings"]) == (True, "ok_radial", True, False)


@pytest.mark.slow
def test_a_pair_that_needs_a_base_to_come_in_carries_the_bar_into_the_dead_end(dead_end, radial_pair, tmp_path):
    """Neither rigid nor swinging does any end-handle pair reach the goal; with the radial
    refinement one does, its leading base in to 0.43 m mid-carry. In full physics the arm
    follows by IK, the friction grasps hold, and the measured reach comes in below 0.45 m."""
    scenario, radial = dead_end
    i, j, plan = radial_pair
    assert plan.flexes and not plan.swings and plan.verify(scenario).ok
    inner = robot_model.GRASP_RADIUS + plan.path(plan.sample())[:, 5:].min()
    assert inner <= 0.45
    out = tmp_path / "radial.json"
    timed(plan).write(out)
    assert check_trajectory_file(out, ASSET_DIR / "scenes" / "dead_end.json", ASSET_DIR / "objects" / "lab_bar.json") == []
    result, _ = execute_pair(scenario, i, j, oracle=radial)
    assert_succeeded_on_plan(result, phases={"lift", "carry", "swing", "lower"})
    assert result.reach_min_m <= 0.45
