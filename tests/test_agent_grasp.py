"""A friction grasp in full physics: drive up, close on the handle, lift 10 cm, hold 5 s."""

import pytest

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
    """No joint, drive or kinematic body links the box to anything."""
    import gymnasium as gym
    import sapien

    env = gym.make("HandleLift-v1", sim_backend="cpu")
    env.reset(seed=0)
    box = env.unwrapped.box._objs[0]
    bodies = [c for c in box.components if isinstance(c, sapien.physx.PhysxRigidBaseComponent)]
    assert len(bodies) == 1 and isinstance(bodies[0], sapien.physx.PhysxRigidDynamicComponent)
    assert not bodies[0].kinematic and not bodies[0].disable_gravity
    assert not [c for c in box.components if isinstance(c, sapien.physx.PhysxJointComponent)]
    for entity in env.unwrapped.scene.sub_scenes[0].entities:
        for comp in entity.components:
            if isinstance(comp, sapien.physx.PhysxJointComponent):
                assert box not in (comp.parent.entity if comp.parent else None, comp.child.entity)
    env.close()
