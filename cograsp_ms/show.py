"""`cograsp show`: one PNG with the plan view, the map-camera image (the CE model's input)
and the simulator's overview render of a scenario."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import matplotlib.pyplot as plt

from cograsp_ms.plan_view import draw_scenario, save_figure
from cograsp_ms.scenario import Scenario


def render_views(scenario: Scenario):
    """(map-camera RGB, overview RGB) rendered by CoGraspTransport-v1 on the CPU."""
    env = gym.make(
        "CoGraspTransport-v1",
        scene=scenario.scene.source,
        object=scenario.obj.source,
        table=scenario.table,
        yaw_rad=scenario.yaw,
        obs_mode="rgb",
        render_mode="rgb_array",
        sim_backend="cpu",
        render_backend="cpu",
    )
    try:
        obs, _ = env.reset(seed=0)
        map_rgb = obs["sensor_data"]["map_camera"]["rgb"][0].cpu().numpy()
        overview = env.render()[0].cpu().numpy()
    finally:
        env.close()
    return map_rgb, overview


def write_show(scenario: Scenario, out: str | Path) -> str:
    map_rgb, overview = render_views(scenario)
    fig, axes = plt.subplots(1, 3, figsize=(15, 5))
    draw_scenario(axes[0], scenario)
    axes[1].imshow(map_rgb)
    axes[1].set_title("map_camera (top-down, image up = +x)", fontsize=8)
    axes[2].imshow(overview)
    axes[2].set_title("overview render", fontsize=8)
    for ax in axes[1:]:
        ax.axis("off")
    fig.tight_layout()
    return save_figure(fig, out)
