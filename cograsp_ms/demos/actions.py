"""The flat action vector of a demonstration file.

ManiSkill's RecordEpisode crashes on a Dict action space (ManiSkill issue #776) and its
replay tool wraps a Dict action space in `FlattenActionSpaceWrapper` before stepping, so
the recording env is wrapped the same way: the stored action is one float32 vector of 26,
robot 0's 13 values then robot 1's (the env's `agents_dict` order), each in control mode
`pd_joint_pos_base_pose`: base pose target x, y, yaw (world frame, m, rad), base velocity
feed-forward vx, vy, wz (m/s, rad/s), the six arm joint targets (rad), and the gripper
(-1 closed, 1 open). `DictActions` sits outside the recorder so the executor keeps
sending the env's own Dict actions.
"""

from __future__ import annotations

import gymnasium as gym

from cograsp_ms import robot_model

AGENT_KEYS = ("dingo_gen3lite-0", "dingo_gen3lite-1")
"""The task's agents, in the order of its Dict action space."""
AGENT_FIELDS = ("base_x", "base_y", "base_yaw", "base_vx", "base_vy", "base_wz", *robot_model.ARM_JOINTS, "gripper")


ACTION_LAYOUT = [f"{key}/{name}" for key in AGENT_KEYS for name in AGENT_FIELDS]
"""Name of each entry of the flat action, e.g. 'dingo_gen3lite-1/joint_3'."""


class DictActions(gym.Wrapper):
    """Takes the env's Dict action and passes it on flattened, in the order
    `FlattenActionSpaceWrapper` (inside) splits it again."""

    def __init__(self, env):
        super().__init__(env)
        keys = tuple(env.unwrapped.single_action_space.keys())
        if keys != AGENT_KEYS:
            raise ValueError(f"expected the agents {AGENT_KEYS} (the documented action layout), the env has {keys}")

    def step(self, action):
        import torch  # here, so the layout above is importable without the simulator's stack

        return self.env.step(torch.cat([torch.as_tensor(action[k]).reshape(1, -1) for k in AGENT_KEYS], dim=1))
