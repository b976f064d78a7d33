"""The lattice search's existence test against the search itself, on random masks."""

import numpy as np
import pytest

from cograsp_ms.planning.search import Workspace, astar, cost_to_go, reachable


def _random_problem(rng, ka: int, kb: int):
    """Two robots' mode stacks on a small lattice (random walls, yaw wrapping), the allowed
    mode pairs and the heuristics the planner would pass."""
    nt, ny, nx = int(rng.integers(1, 7)), int(rng.integers(3, 12)), int(rng.integers(3, 12))
    density = rng.uniform(0.35, 0.85)
    modes_a = (rng.random((ka, nt, ny, nx)) < density).astype(np.uint8)
    modes_b = (rng.random((kb, nt, ny, nx)) < density).astype(np.uint8)
    allowed = (rng.random((ka, kb)) < 0.8).astype(np.uint8)
    start = np.array([rng.integers(nt), rng.integers(ny), rng.integers(nx), rng.integers(ka), rng.integers(kb)])
    goal = rng.uniform(0, [nx - 1, ny - 1])

    def to_goal(free):
        return cost_to_go(free.astype(np.uint8), goal[0], goal[1], 1.5, 0.0, 0.0, 1.0, 0.3, 1.0)

    h_plane = np.maximum(to_goal(modes_a.any(axis=(0, 1))[None])[0], to_goal(modes_b.any(axis=(0, 1))[None])[0])
    h_cell = to_goal(modes_a.any(axis=0) & modes_b.any(axis=0))
    return modes_a, modes_b, allowed, start, h_cell, h_plane


@pytest.mark.parametrize("ka, kb", [(1, 1), (3, 1), (3, 3)])
def test_reachable_says_whether_astar_finds_a_path(ka, kb):
    """Over 300 random problems per mode count, with paths and without (both common),
    `reachable` answers what `astar` does: the same states, moves and goal test."""
    rng = np.random.default_rng(ka * 10 + kb)
    answers = []
    workspace = Workspace()
    swing = np.full(max(ka, kb), 0.5)
    for _ in range(300):
        modes_a, modes_b, allowed, start, h_cell, h_plane = _random_problem(rng, ka, kb)
        states = ka * kb * modes_a[0].size
        epoch = workspace.next(states)
        path = astar(
            modes_a, modes_b, allowed, swing, swing, start, h_cell, h_plane, 1.0, 0.3, 1.0, workspace.g, workspace.move, workspace.stamp, epoch
        )
        exists = reachable(modes_a, modes_b, allowed, start, h_cell, h_plane, workspace.stamp, workspace.next(states))
        assert exists == (len(path) > 0)
        answers.append(exists)
    assert 0.15 < np.mean(answers) < 0.85
