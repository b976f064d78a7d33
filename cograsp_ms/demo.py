"""`cograsp demo`: one lab scenario end to end with the bundled CE model.

Render the task's top-down map, find the grasp candidates, rank every pair with the CE
model, and run the evaluation protocol on its order (plan the best pair, time it with
TOPP-RA, execute it in full physics, filmed; the next pair only if it fails). Writes the
mp4, summary.png (the map, the top-5 pairs, the executed trajectory) and summary.json.
"""

from __future__ import annotations

import time
from pathlib import Path

from cograsp_ms.recording import VIDEO_FPS, VIDEO_SIZE
from cograsp_ms.writing import write_json_atomic

DEMO_SCENARIO = ("lab_bar", 0, 0)
"""(object, table, yaw index) of the shipped `lab` split's scenario."""
TOP = 5


def run_demo(out: str | Path, video_size: tuple[int, int] = VIDEO_SIZE, video_fps: int = VIDEO_FPS) -> dict:
    from cograsp_ms.candidates import grasp_candidates
    from cograsp_ms.dataset.record import MapRenderer
    from cograsp_ms.dataset.splits import load_split
    from cograsp_ms.evaluation.protocol import run_episode
    from cograsp_ms.execution import execute_plan
    from cograsp_ms.oracle import FeasibilityOracle
    from cograsp_ms.policies.pair_policies import BUNDLED_MODEL, CEPolicy, PairQuery
    from cograsp_ms.video import VideoSettings

    start = time.perf_counter()
    entry = next(e for e in load_split("lab").scenarios if (Path(e.object).stem, e.table, e.yaw_index) == DEMO_SCENARIO)
    scenario = entry.load()
    candidates = grasp_candidates(scenario)
    renderer = MapRenderer()
    try:
        map_image = renderer.render(entry)[0]
    finally:
        renderer.close()
    oracle = FeasibilityOracle(scenario, candidates=candidates)
    query = PairQuery(scenario, candidates, [0, 0], lambda: map_image, oracle)
    policy = CEPolicy()
    ranked = policy.order(query)[:TOP]
    video = VideoSettings(str(out), video_size, video_fps, map_image)
    episode = run_episode(query, policy, TOP, lambda i, j, plan: execute_plan(scenario, (candidates[i], candidates[j]), plan, video))
    last = episode["attempts"][-1]
    plan, _ = query.plan(*last["pair"])
    png = write_summary_png(Path(out) / "summary.png", scenario, candidates, map_image, ranked, plan, last)
    summary = {
        "scenario": entry.key(),
        "model": str(BUNDLED_MODEL.name),
        "candidates": len(candidates),
        "top_pairs": [list(p) for p in ranked],
        "pair": last["pair"],
        "success": episode["success"],
        "reason": last["reason"],
        "attempts": episode["attempts"],
        "planner_calls": episode["planner_calls"],
        "video": last.get("video"),
        "summary_png": png,
        "seconds": time.perf_counter() - start,
        "provenance": oracle.planner.provenance,
    }
    write_json_atomic(Path(out) / "summary.json", summary)
    return summary


def write_summary_png(path: Path, scenario, candidates, map_image, top_pairs, plan, attempt) -> str:
    """Three panels: the map the model saw, its top pairs on the plan view, the executed
    pair's planned trajectory with the physical outcome."""
    import matplotlib.pyplot as plt

    from cograsp_ms.plan_view import draw_candidates, draw_scenario, draw_swept, save_figure
    from cograsp_ms.planning.trajectory import timed

    fig, axes = plt.subplots(1, 3, figsize=(16, 5.6))
    axes[0].imshow(map_image)
    axes[0].set_title("map_camera: the CE model's image input", fontsize=9)
    axes[0].axis("off")
    draw_scenario(axes[1], scenario)
    draw_candidates(axes[1], candidates)
    for rank, (i, j) in enumerate(top_pairs, 1):
        a, b = candidates[i], candidates[j]
        axes[1].plot([a.x_r, b.x_r], [a.y_r, b.y_r], "-o", lw=2.5 if rank == 1 else 1, ms=4, label=f"#{rank}: ({i}, {j})", zorder=6)
    axes[1].legend(fontsize=7, loc="best")
    axes[1].set_title(f"CE model's top {len(top_pairs)} of {len(candidates)} candidates' pairs", fontsize=9)
    i, j = attempt["pair"]
    draw_scenario(axes[2], scenario, robot_poses=[candidates[k].base_pose for k in (i, j)])
    if plan is not None:
        draw_swept(axes[2], scenario, timed(plan))
    outcome = "carried to the goal" if attempt["success"] else attempt["reason"]
    axes[2].set_title(f"pair ({i}, {j}) in full physics: {outcome}", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)
