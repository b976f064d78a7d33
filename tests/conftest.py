from contextlib import contextmanager

import gymnasium as gym
import numpy as np
import pytest
import torch

import cograsp_ms  # noqa: F401  (registers the agent and tasks)


def make_empty(**kwargs):
    kwargs.setdefault("sim_backend", "cpu")
    return gym.make("Empty-v1", robot_uids="dingo_gen3lite", **kwargs)


def hold_qpos(env, qpos, steps=20):
    """Put the robot at `qpos` and keep the pd_joint_pos controllers on it for `steps`."""
    agent = env.unwrapped.agent
    qpos = np.asarray(qpos, dtype=np.float32)
    agent.robot.set_qpos(torch.tensor(qpos)[None])
    agent.robot.set_qvel(torch.zeros(1, len(qpos)))
    gripper = 1.0 if qpos[-1] > 0.02 else -1.0
    action = torch.tensor(np.concatenate([np.zeros(3), qpos[3:9], [gripper]]), dtype=torch.float32)[None]
    for _ in range(steps):
        env.step(action)


@pytest.fixture(scope="module")
def _joint_pos_env_and_state():
    with closing(make_empty(control_mode="pd_joint_pos")) as env:
        env.reset(seed=0)
        yield env, env.unwrapped.get_state_dict()


@pytest.fixture
def joint_pos_env(_joint_pos_env_and_state):
    """A pd_joint_pos env made once per module (about 2 s with its close) and reset to its
    first state for each test, so no test sees the robot another one moved."""
    env, state = _joint_pos_env_and_state
    env.reset(seed=0, options=dict(reset_to_env_states=dict(env_states=state)))
    return env


def assert_held_only_by_friction(env, actor):
    """No joint, drive or kinematic body links `actor` to anything; gravity acts on it."""
    import sapien

    entity = actor._objs[0]
    bodies = [c for c in entity.components if isinstance(c, sapien.physx.PhysxRigidBaseComponent)]
    assert len(bodies) == 1 and isinstance(bodies[0], sapien.physx.PhysxRigidDynamicComponent)
    assert not bodies[0].kinematic and not bodies[0].disable_gravity
    for scene_entity in env.unwrapped.scene.sub_scenes[0].entities:
        for comp in scene_entity.components:
            if isinstance(comp, sapien.physx.PhysxJointComponent):
                linked = {comp.child.entity, comp.parent.entity if comp.parent is not None else None}
                assert entity not in linked


@contextmanager
def closing(env):
    """An env closed however the test ends (environments must not leak between tests)."""
    try:
        yield env
    finally:
        env.close()
