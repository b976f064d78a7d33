"""One dataset record per scenario: the planner's labels and the rendered map.

Two pure per-scenario functions, so any backend (process pool, Ray) runs the same code:
`label_record` needs only the planner and numpy (workers start in a fraction of a second
and stay small); `MapRenderer.render` needs SAPIEN, and keeps one simulated scene per
process that it reconfigures from scenario to scenario instead of building a new env.

Model frame (docs/FORMATS.md): coordinates are divided into the map camera's square, so
x_map = (x - cx) / (side / 2), y_map = (y - cy) / (side / 2) with (cx, cy, side) the
scenario's `map_extent`: positions are in [-1, 1] in the same frame the map image shows
(image up = +x, image right = -y), whatever the scene's size.
"""

from __future__ import annotations

import os
import resource
import time
import zlib

import numpy as np

from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.dataset.splits import SplitScenario
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.planning.planner import PlannerConfig

V_FIELDS = ("x", "y")
G_FIELDS = ("x_r", "y_r", "x_g", "y_g", "cos_yaw", "sin_yaw")


def to_map_frame(scenario, xy: np.ndarray) -> np.ndarray:
    cx, cy, side = scenario.map_extent
    return (np.asarray(xy, dtype=float) - [cx, cy]) / (side / 2)


def model_inputs(scenario, candidates) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(V (n, 2), G (m, 6), handle (m,)) in the model frame (docs/FORMATS.md): what a
    dataset record stores and what a CE policy feeds the model at evaluation."""
    world = np.array([c.as_list() for c in candidates], dtype=float).reshape(-1, 6)
    outline = np.array(scenario.object_shape().exterior.coords[:-1])
    G = np.concatenate(
        [to_map_frame(scenario, world[:, 0:2]), to_map_frame(scenario, world[:, 2:4]), np.cos(world[:, 4:5]), np.sin(world[:, 4:5])], axis=1
    )
    return to_map_frame(scenario, outline).astype(np.float32), G.astype(np.float32), world[:, 5].astype(np.int64)


def label_record(entry: SplitScenario, config: PlannerConfig, teams: int | None = None, seed: int = 0) -> dict:
    """Candidates, the object outline and every pair's label and reason code (no simulator);
    with `teams` (a three-robot dataset), also the triples' (every triple on three different
    handles, or a uniform sample of `teams` of them where there are more; the draw seeded by
    `seed` and the scenario's key)."""
    start = time.perf_counter()
    scenario = entry.load()
    candidates = grasp_candidates(scenario)
    candidate_seconds = time.perf_counter() - start
    oracle = FeasibilityOracle(scenario, config, candidates=candidates)
    labels = oracle.label_all()
    V, G, handle = model_inputs(scenario, candidates)
    extra = {}
    if teams is not None:
        team = oracle.label_triples(teams, [seed, zlib.crc32(entry.key().encode())])
        extra = {"triples": team.triples, "triple_reason": team.codes, "team_label_seconds": team.seconds}
    return {
        **extra,
        "V": V,
        "G": G,
        "handle": handle.astype(np.int16),
        "candidates_world": np.array([c.as_list() for c in candidates], dtype=float).reshape(-1, 6),
        "S": labels.S.astype(bool),
        "reason": labels.codes,
        "candidate_seconds": candidate_seconds,
        "label_seconds": labels.seconds,
        "worker": os.getpid(),
        "peak_rss_bytes": peak_rss_bytes(),
    }


def peak_rss_bytes() -> int:
    """This process's peak resident memory so far (Linux reports ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


class MapRenderer:
    """The task's `map_camera` image of scenarios, from one env reconfigured per scenario."""

    def __init__(self, size: int = 224):
        self.size, self.env = size, None

    def render(self, entry: SplitScenario, seed: int = 0) -> tuple[np.ndarray, float]:
        """(map image (size, size, 3) uint8, seconds)."""
        start = time.perf_counter()
        scenario = dict(scene=entry.scene, object=entry.object, table=entry.table, yaw_rad=entry.yaw)
        if self.env is None:
            self.env = self._make(scenario)
        obs, _ = self.env.reset(seed=seed, options=dict(scenario=scenario))
        image = obs["sensor_data"]["map_camera"]["rgb"][0].cpu().numpy()
        return np.ascontiguousarray(image, dtype=np.uint8), time.perf_counter() - start

    def _make(self, scenario: dict):
        import gymnasium as gym

        import cograsp_ms  # noqa: F401  (registration)

        return gym.make("CoGraspTransport-v1", **scenario, map_size=self.size, obs_mode="rgb", sim_backend="cpu", render_backend="cpu")

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
            self.env = None
