"""Full-physics execution of planned pairs: friction grasps, tracking, checks."""

import math

import numpy as np
import pytest
from conftest import assert_held_only_by_friction, assert_succeeded_on_plan, closing

from cograsp_ms.execution import execute_pair, make_env
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.planning.formation import relative_pose
from cograsp_ms.planning.planner import FAST
from cograsp_ms.planning.trajectory import TimedTrajectory
from cograsp_ms.policies.transport_executor import ExecutionResult, ObjectFeedback, Tracking, TransportExecutor
from cograsp_ms.reasons import Reason
from cograsp_ms.scenario import Scenario


def first_feasible(oracle, seed=0):
    rng = np.random.default_rng(seed)
    m = len(oracle.candidates)
    for _ in range(500):
        i, j = (int(v) for v in rng.choice(m, size=2, replace=False))
        if oracle.plan(i, j)[0] is not None:
            return i, j
    raise AssertionError("no feasible pair found")


@pytest.mark.slow
def test_planned_pair_carries_the_object_to_the_goal():
    """A training scene's first feasible pair (filmed carries are the demo's test,
    tests/test_cli.py, and the evaluation's, tests/test_evaluation.py)."""
    scenario = Scenario.load("train_a", "long_bar", 2, 5)
    oracle = FeasibilityOracle(scenario)
    i, j = first_feasible(oracle)
    result, video = execute_pair(scenario, i, j, oracle=oracle)
    assert_succeeded_on_plan(result, phases={"lift", "carry", "lower"})
    assert 0.35 <= result.reach_min_m and result.reach_max_m <= 0.70 and video is None


@pytest.mark.slow
def test_pair_whose_base_must_swing_carries_the_object(tmp_path):
    """A lab pair only the refinement plans: the arm follows the base's swing about the
    handle by IK and the friction grasp holds."""
    scenario = Scenario.load("lab", "lab_bar", 0, 0)
    oracle = FeasibilityOracle(scenario)
    m = len(oracle.candidates)
    i, j = next((i, j) for i in range(m) for j in range(i + 1, m) if oracle.plan(i, j)[1] == "ok_swing")
    result, _ = execute_pair(scenario, i, j, oracle=oracle)
    assert_succeeded_on_plan(result, phases={"lift", "carry", "swing", "lower"})


@pytest.mark.slow
def test_tight_passage_pair_keeps_the_object_within_the_planner_clearance():
    """A swinging pair through the L corridor (0.9 m, a 0.7 m door at its end) planned with
    under 2 cm to spare: it succeeds, and in no phase does the object run as far off its
    plan as the clearance the planner kept for it."""
    scenario = Scenario.load("l_corridor", "lab_bar", 1, 0)
    oracle = FeasibilityOracle(scenario)
    plan, reason = oracle.plan(1, 11)
    assert plan is not None and reason == Reason.OK_SWING
    assert plan.verify(scenario).min_clearance_m < 0.02
    result, _ = execute_pair(scenario, 1, 11, oracle=oracle)
    assert_succeeded_on_plan(result, phases={"lift", "carry", "swing", "lower"})
    for stats in result.tracking_by_phase.values():
        assert stats["object_pos_err_max_m"] < FAST.object_clearance, stats


def test_trajectory_forced_through_a_wall_fails_with_collision():
    """Bypass the planner: drive the grasped bar straight east into the lab's dividing wall."""
    scenario = Scenario.load("lab", "lab_bar", 0, 0)
    oracle = FeasibilityOracle(scenario)
    cands = oracle.candidates
    # robots at both ends of the bar, facing along it
    i = min((k for k, c in enumerate(cands) if c.handle == 0), key=lambda k: abs(np.sin(cands[k].yaw)))
    j = min((k for k, c in enumerate(cands) if c.handle == 1), key=lambda k: abs(np.sin(cands[k].yaw)))
    start = np.array(scenario.start_pose)
    t = np.arange(0, 12.0, 0.02)
    shift = np.clip(0.25 * (t - 1.0), 0, None)  # 0.25 m/s east after a second at rest
    obj = start + np.stack([shift, 0 * t, 0 * t], axis=1)
    robots = np.stack([np.array(cands[k].base_pose) + np.stack([shift, 0 * t, 0 * t], axis=1) for k in (i, j)], axis=1)
    trajectory = TimedTrajectory(t, obj, robots, np.array([[cands[i].x_g, cands[i].y_g], [cands[j].x_g, cands[j].y_g]]))
    with closing(make_env(scenario, [cands[i].base_pose, cands[j].base_pose], render=False)) as env:
        env.reset(seed=0)
        assert_held_only_by_friction(env, env.unwrapped.object)
        executor = TransportExecutor(env, trajectory, (cands[i].handle, cands[j].handle))
        result = executor.run()
    assert not result.success and not result.task_success
    assert result.reason == result.step_failure == Reason.COLLISION
    assert result.to_json()["step_failure"] == "collision"
    carried = executor.tracking.phase == "carry"
    assert carried.any() and np.all(np.isfinite(executor.tracking.object_pos[carried]))


def test_infeasible_result_has_nothing_measured():
    result = ExecutionResult.infeasible(Reason.BASES_OVERLAP)
    assert not result.success and result.reason == Reason.PLAN_INFEASIBLE and result.step_failure is None
    report = result.to_json()
    assert report["reason"] == "plan_infeasible" and report["plan_reason"] == "bases_overlap" and "tracking" not in report
    assert math.isnan(report["max_slip_m"]) and math.isnan(report["object_pos_err_max_m"])
    assert report["tracking_by_phase"] == {}


def test_tracking_statistics_per_phase():
    phases = ["lift"] * 2 + ["carry"] * 100
    errors = [[0.001, 0.0, 0.0, 0.0, 0.0, 0.0]] * 2 + [[k / 1000, 0.01, 0.002, 0.003, 0.0, 0.0] for k in range(100)]
    tracking = Tracking.from_rows(phases, errors)
    stats = tracking.distribution(("max", "p50", "p99"))
    assert stats["object_pos_err_max_m"] == pytest.approx(0.099)
    assert stats["object_pos_err_p50_m"] == pytest.approx(np.median([0.001, 0.001, *np.arange(100) / 1000]))
    assert stats["base_pos_err_max_m"] == pytest.approx(0.003)
    by_phase = tracking.by_phase()
    assert list(by_phase) == ["lift", "carry"] and by_phase["lift"]["steps"] == 2
    assert by_phase["lift"]["object_pos_err_max_m"] == pytest.approx(0.001)


def test_object_feedback_moves_the_formation_rigidly_within_its_limit():
    """The correction turns and shifts both bases together (their poses relative to each
    other, and so the grasps, unchanged) against the object's error, up to the limit."""
    planned_object, bases = np.array([1.0, 2.0, 0.3]), [np.array([0.5, 2.4, -0.2]), np.array([1.6, 1.7, 2.8])]
    feedback = ObjectFeedback(gain=0.5, limit=(0.03, 0.03))
    feedback.update(np.array([0.01, 0.0, 0.004]))
    np.testing.assert_allclose(feedback.correction, [-0.005, 0.0, -0.002])
    moved = [feedback.apply(planned_object, b) for b in bases]
    np.testing.assert_allclose(relative_pose(moved[0], moved[1]), relative_pose(bases[0], bases[1]), atol=1e-12)
    np.testing.assert_allclose(feedback.apply(planned_object, planned_object), planned_object + feedback.correction)
    for _ in range(100):
        feedback.update(np.array([0.05, 0.05, 0.1]))
    assert np.hypot(*feedback.correction[:2]) == pytest.approx(0.03) and feedback.correction[2] == pytest.approx(-0.03)
    open_loop = ObjectFeedback(gain=0.0)
    open_loop.update(np.array([0.05, 0.05, 0.1]))
    np.testing.assert_array_equal(open_loop.apply(planned_object, bases[0]), bases[0])
