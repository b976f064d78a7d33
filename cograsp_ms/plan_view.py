"""Plan-view drawing of a scenario (matplotlib): walls, rooms, tables, object, handles,
goal and the two robot footprints. Later stages draw candidates and paths on top."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from shapely.plotting import plot_polygon  # noqa: E402

from cograsp_ms import robot_model, success  # noqa: E402
from cograsp_ms.scenario import Scenario  # noqa: E402


def _fill(ax, shape, **style):
    """Polygons and multipolygons, holes included (the wall union is a ring)."""
    if not shape.is_empty:
        plot_polygon(shape, ax=ax, add_points=False, **style)


def draw_scenario(ax, scenario: Scenario, robot_poses=None) -> None:
    scene = scenario.scene
    for room in scene.rooms:
        _fill(ax, room.shape, facecolor="#f4f1ea", edgecolor="none")
        ax.text(*room.centre, room.id, ha="center", va="center", fontsize=7, color="#998")
    _fill(ax, scenario.walls, facecolor="#777", edgecolor="#555")
    for i, table in enumerate(scene.tables):
        _fill(ax, table.shape, facecolor="#c8a27a", edgecolor="#8a6a4a")
        ax.text(*table.centre, f"T{i}", ha="center", va="center", fontsize=6)
    _fill(ax, scenario.object_shape(), facecolor="#3366cc", edgecolor="#224488", alpha=0.8)
    handles = scenario.handle_points()
    ax.scatter(handles[:, 0], handles[:, 1], s=8, c="white", edgecolors="black", linewidths=0.5, zorder=3)
    gx, gy = scenario.goal
    ax.add_patch(plt.Circle((gx, gy), success.GOAL_TOLERANCE, color="#2a2", alpha=0.5))
    ax.text(gx, gy, "goal", ha="center", va="center", fontsize=7)
    for pose in scene.parking if robot_poses is None else robot_poses:
        _fill(ax, robot_model.footprint_polygon(pose), facecolor="#e6b800", edgecolor="#333", alpha=0.7)
    (x0, y0), (x1, y1) = scene.bounds
    ax.set_xlim(x0 - 0.2, x1 + 0.2)
    ax.set_ylim(y0 - 0.2, y1 + 0.2)
    ax.set_aspect("equal")
    ax.set_title(f"{scene.name} / {scenario.obj.name} / table {scenario.table} / yaw {scenario.yaw:+.2f}", fontsize=8)


def draw_candidates(ax, candidates, highlight=()) -> None:
    xs = [c.x_r for c in candidates]
    ys = [c.y_r for c in candidates]
    ax.scatter(xs, ys, s=4, c="#d4a000", zorder=4)
    for k in highlight:
        c = candidates[k]
        ax.plot([c.x_r, c.x_g], [c.y_r, c.y_g], color="#c00", lw=1, zorder=5)
        ax.text(c.x_r, c.y_r, str(k), fontsize=7, color="#c00", zorder=6)


def draw_swept(ax, scenario: Scenario, trajectory, every: int = 25) -> None:
    """Object outlines and every base's footprint along a timed trajectory."""
    from shapely import affinity

    for k in range(0, len(trajectory.t), every):
        x, y, yaw = trajectory.object[k]
        outline = affinity.translate(affinity.rotate(scenario.carried_outline, yaw, origin=(0, 0), use_radians=True), x, y)
        _fill(ax, outline, facecolor="none", edgecolor="#3366cc", linewidth=0.5, alpha=0.6)
        for pose in trajectory.robots[k]:
            _fill(ax, robot_model.footprint_polygon(pose), facecolor="none", edgecolor="#e6b800", linewidth=0.5, alpha=0.6)
    for i in range(trajectory.robots.shape[1]):
        ax.plot(trajectory.robots[:, i, 0], trajectory.robots[:, i, 1], lw=1, color=("#c60", "#06c", "#393")[i % 3])


def save_figure(fig, out) -> str:
    """Write a figure atomically (no half-written file on failure)."""
    from cograsp_ms.writing import atomic_output

    try:
        with atomic_output(out) as tmp:
            fig.savefig(tmp, dpi=120, format="png")
    finally:
        plt.close(fig)
    return str(out)
