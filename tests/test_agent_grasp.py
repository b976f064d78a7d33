"""A friction grasp in full physics: drive up, close on the handle, lift 10 cm, hold 5 s."""

import pytest
from conftest import assert_held_only_by_friction, closing

from cograsp_ms.lift_demo import run_handle_lift


@pytest.fixture(scope="module")
def lift():
    return run_handle_lift()


def test_lifts_box_ten_centimetres(lift):
    assert lift.success
    assert lift.lift_m == pytest.approx(0.10, abs=0.005)


def test_holds_five_seconds_without_slip(lift):
    assert lift.grasped_throughout
    assert lift.hold_s >= 5.0
    assert lift.max_slip_m < 0.005


def test_only_friction_holds_the_box():
    import gymnasium as gym

    with closing(gym.make("HandleLift-v1", sim_backend="cpu")) as env:
        env.reset(seed=0)
        assert_held_only_by_friction(env, env.unwrapped.box)
