"""Full-physics execution of planned pairs: friction grasps, tracking, checks."""

import numpy as np
import pytest

from cograsp_ms.execution import execute_pair, make_env
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.planning.trajectory import TimedTrajectory
from cograsp_ms.policies.transport_executor import TransportExecutor
from cograsp_ms.scenario import Scenario
from conftest import assert_held_only_by_friction


def first_feasible(oracle, seed=0):
    rng = np.random.default_rng(seed)
    m = len(oracle.candidates)
    for _ in range(500):
        i, j = (int(v) for v in rng.choice(m, size=2, replace=False))
        if oracle.plan(i, j)[0] is not None:
            return i, j
    raise AssertionError("no feasible pair found")


@pytest.mark.slow
@pytest.mark.parametrize("scene,obj,table,yaw", [("lab", "lab_bar", 0, 0), ("train_a", "long_bar", 2, 5)])
def test_planned_pair_carries_the_object_to_the_goal(tmp_path, scene, obj, table, yaw):
    scenario = Scenario.load(scene, obj, table, yaw)
    oracle = FeasibilityOracle(scenario)
    i, j = first_feasible(oracle)
    result, video = execute_pair(scenario, i, j, video_dir=tmp_path, oracle=oracle)
    assert result.success, result
    assert result.max_slip_m < 0.02
    assert 0.35 <= result.reach_min_m and result.reach_max_m <= 0.70
    assert result.final_pos_err_m <= 0.25
    assert video is not None and (tmp_path / video.split("/")[-1]).stat().st_size > 10_000


@pytest.mark.slow
def test_pair_whose_base_must_swing_carries_the_object(tmp_path):
    """A lab pair only the refinement plans: the arm follows the base's swing about the
    handle by IK and the friction grasp holds."""
    scenario = Scenario.load("lab", "lab_bar", 0, 0)
    oracle = FeasibilityOracle(scenario)
    m = len(oracle.candidates)
    i, j = next((i, j) for i in range(m) for j in range(i + 1, m) if oracle.plan(i, j)[1] == "ok_swing")
    result, _ = execute_pair(scenario, i, j, oracle=oracle)
    assert result.success, result
    assert result.max_slip_m < 0.02
    assert result.final_pos_err_m <= 0.25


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
    env = make_env(scenario, [cands[i].base_pose, cands[j].base_pose], render=False)
    env.reset(seed=0)
    assert_held_only_by_friction(env, env.unwrapped.object)
    result = TransportExecutor(env, trajectory, (cands[i].handle, cands[j].handle)).run()
    env.close()
    assert not result.success
    assert result.reason == "collision"
