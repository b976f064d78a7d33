"""The lattice search's existence test against the search itself, on random masks."""

import numpy as np
import pytest

from cograsp_ms.planning.search import NO_SWEEPS, Workspace, astar, cost_to_go, decode, reachable


def _random_problem(rng, ka: int, kb: int):
    """Two robots' mode stacks on a small lattice (random walls, yaw wrapping), the allowed
    mode pairs, the sweep masks (where a robot has modes: random, within both ends' masks)
    and the heuristics the planner would pass."""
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
    sweep_a, sweep_b = (
        (rng.random((k - 1, nt, ny, nx)) < 0.7).astype(np.uint8) & modes[:-1] & modes[1:] if k > 1 else NO_SWEEPS
        for k, modes in ((ka, modes_a), (kb, modes_b))
    )
    return modes_a, modes_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane


@pytest.mark.parametrize("ka, kb", [(1, 1), (3, 1), (3, 3)])
def test_reachable_says_whether_astar_finds_a_path(ka, kb):
    """Over 300 random problems per mode count, with paths and without (both common),
    `reachable` answers what `astar` does: the same states, moves and goal test."""
    rng = np.random.default_rng(ka * 10 + kb)
    answers = []
    workspace = Workspace()
    swing = np.full(max(ka, kb), 0.5)
    for _ in range(300):
        modes_a, modes_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane = _random_problem(rng, ka, kb)
        states = ka * kb * modes_a[0].size
        path = astar(modes_a, modes_b, allowed, swing, swing, sweep_a, sweep_b, start, h_cell, h_plane, 1.0, 0.3, 1.0, *workspace.next(states))
        exists = reachable(modes_a, modes_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane, *workspace.next(states, costs=False))
        assert exists == (len(path) > 0)
        answers.append(exists)
    assert 0.15 < np.mean(answers) < 0.85


def test_a_path_swings_only_where_its_sweep_masks_are_clear():
    """A swing of either robot is taken only at a cell its sweep mask marks clear (the
    planner's test of a whole swing, `sweeps`), and blocking the sweeps of the swings a
    path took makes the search find another way or none, never the same one."""
    rng = np.random.default_rng(11)
    workspace, swing, checked, changed = Workspace(), np.full(3, 0.5), 0, 0
    for _ in range(300):
        modes_a, modes_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane = _random_problem(rng, 3, 3)
        states = 9 * modes_a[0].size
        path = astar(modes_a, modes_b, allowed, swing, swing, sweep_a, sweep_b, start, h_cell, h_plane, 1.0, 0.3, 1.0, *workspace.next(states))
        t, iy, ix, ma, mb = decode(path, modes_a.shape[1:], 3)
        swings = [k for k in range(1, len(path)) if ma[k] != ma[k - 1] or mb[k] != mb[k - 1]]
        for k in swings:
            sweep, lower = (sweep_a, min(ma[k], ma[k - 1])) if ma[k] != ma[k - 1] else (sweep_b, min(mb[k], mb[k - 1]))
            assert sweep[lower, t[k], iy[k], ix[k]]
            sweep[lower, t[k], iy[k], ix[k]] = 0
        checked += len(swings)
        if swings:
            again = astar(modes_a, modes_b, allowed, swing, swing, sweep_a, sweep_b, start, h_cell, h_plane, 1.0, 0.3, 1.0, *workspace.next(states))
            assert len(again) != len(path) or not np.array_equal(again, path)
            changed += 1
    assert checked > 25 and changed > 15


@pytest.mark.parametrize("ka, kb", [(3, 1), (3, 3)])
def test_the_union_of_the_modes_has_a_path_wherever_the_swinging_search_has_one(ka, kb):
    """The planner's pre-check for swinging searches (TransportPlanner._reaches) floods each
    robot's modes merged into one mask, swings free: every path of the search with modes is
    a path there, so "no path in the union" may end a search. On 300 random problems it
    never misses a path, and it does end some searches that have none."""
    rng = np.random.default_rng(7 + ka * kb)
    workspace = Workspace()
    ended = 0
    for _ in range(300):
        modes_a, modes_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane = _random_problem(rng, ka, kb)
        states = ka * kb * modes_a[0].size
        exists = reachable(modes_a, modes_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane, *workspace.next(states, costs=False))
        union_a, union_b = modes_a.max(axis=0, keepdims=True), modes_b.max(axis=0, keepdims=True)
        union_start = np.array([*start[:3], 0, 0])
        relaxed = reachable(
            union_a, union_b, np.ones((1, 1), np.uint8), NO_SWEEPS, NO_SWEEPS, union_start, h_cell, h_plane, *workspace.next(states, costs=False)
        )
        assert relaxed or not exists
        ended += not relaxed
    assert ended > 30


def test_the_searches_refuse_workspace_arrays_smaller_than_their_state_space():
    """An array read from the Workspace before `next` grew it would be written past its end
    (numba does not check bounds): the kernels refuse it instead of corrupting the heap."""
    rng = np.random.default_rng(3)
    modes_a, modes_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane = _random_problem(rng, 3, 3)
    workspace = Workspace()
    small = workspace.stamp  # taken before the search's `next`: empty
    _, epoch = workspace.next(9 * modes_a[0].size, costs=False)
    with pytest.raises(ValueError, match="fewer than the states"):
        reachable(modes_a, modes_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane, small, epoch)
    swing = np.full(3, 0.5)
    g, move, stamp, epoch = workspace.next(9 * modes_a[0].size)
    with pytest.raises(ValueError, match="smaller than the state space"):
        astar(modes_a, modes_b, allowed, swing, swing, sweep_a, sweep_b, start, h_cell, h_plane, 1.0, 0.3, 1.0, g[:5], move, stamp, epoch)
