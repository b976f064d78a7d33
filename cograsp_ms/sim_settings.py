"""Physics settings shared by every task that grasps by friction.

PHYSICS_NOTES measured a friction-only carry in SAPIEN: it holds at 120-240 Hz with TGS
and >= 10 position iterations, and creeps and drops at 60 Hz with 4/1 iterations.
"""

SIM_FREQ = 120
CONTROL_FREQ = 20
GRASP_SCENE_CONFIG = dict(solver_position_iterations=20, solver_velocity_iterations=4, enable_tgs=True)
HANDLE_MATERIAL = dict(static_friction=1.0, dynamic_friction=1.0, restitution=0.0)
"""Handles get the same mu ~ 1 as the pads (PHYSICS_NOTES)."""


def grasp_sim_config():
    """ManiSkill SimConfig for tasks that grasp by friction (control at 20 Hz)."""
    from mani_skill.utils.structs.types import SceneConfig, SimConfig

    return SimConfig(sim_freq=SIM_FREQ, control_freq=CONTROL_FREQ, scene_config=SceneConfig(**GRASP_SCENE_CONFIG))
