"""A* over the SE(2) lattice for a formation whose free cells are the AND of masks, with
optional swing modes per robot (formation flexibility).

State: (mode of robot a, mode of robot b, yaw, y, x). Each robot has a stack of masks,
one per swing mode (a rigid search has one mode each). Moves: the 8 planar neighbours
at fixed yaw and one yaw step either way (wrapping), all at fixed modes, plus one
robot's swing to the neighbouring mode in place (allowed if the new mode is free there,
the two modes keep the bases apart and, where the robot has sweep masks, its base clears
the whole swing there). Cost: planar length plus `yaw_radius` times the
turned angle (the arc a point that far from the object centre sweeps) plus the swing's
cost.

Heuristic: the exact cost of the search relaxed to the object alone (`cost_to_go` of the
object's mask, one Dijkstra per scenario), and relaxed further to the plane for each
robot (the 8-connected distance through the cells where its mask is free at some yaw
and mode, one small Dijkstra per candidate); the larger of them. Both are consistent,
follow the walls and doors instead of the straight line (a search that must leave its
room through a door no longer floods the room first, nor one that must turn the object
to pass it), and a start they cannot reach ends the search at
once. The search's arrays live in a `Workspace` reused across searches: stamps mark the
states a search has touched, so nothing of the size of the state space is cleared or
allocated per search.

Whether a path exists at all (a single robot's pruning, a pair's pre-checks) is asked far
more often than for a path, and in tight scenes the answer is mostly no, which A* can only
give after ordering every reachable state through its heap. `reachable` answers over the
same states, moves and goal test with a depth-first flood instead: constant work a state,
and, as it takes the neighbour nearest the goal (by the same heuristic) first, about as
quick as a greedy search where there is a path.
"""

from __future__ import annotations

import numba
import numpy as np

_DX = np.array([1, -1, 0, 0, 1, 1, -1, -1, 0, 0, 0, 0, 0, 0])
_DY = np.array([0, 0, 1, -1, 1, -1, 1, -1, 0, 0, 0, 0, 0, 0])
_DT = np.array([0, 0, 0, 0, 0, 0, 0, 0, 1, -1, 0, 0, 0, 0])
_DA = np.array([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, -1, 0, 0])
_DB = np.array([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, -1])
_START = 255
"""Move code of the start state (no parent)."""
NO_SWEEPS = np.zeros((0, 1, 1, 1), dtype=np.uint8)
"""A robot's sweep masks where its swings are tested at their two modes only (`astar`)."""
_TIE = 1e-6
"""Among states of (nearly) equal f, the one nearer the goal is expanded first: many
orders of the same moves cost the same, and the search need not try them all."""


class Workspace:
    """The per-state arrays of the search (cost, the move that reached the state, stamp),
    kept across searches and grown on demand."""

    def __init__(self):
        self.g = np.empty(0, dtype=np.float32)
        self.move = np.empty(0, dtype=np.uint8)
        self.stamp = np.zeros(0, dtype=np.uint16)
        self.epoch = 0

    def next(self, states: int, costs: bool = True) -> tuple:
        """The trailing arguments of a new search over `states` states: `(g, move, stamp,
        epoch)` for `astar`, `(stamp, epoch)` for `reachable` (`costs` False: an existence
        flood needs only the stamps; on a fallback lattice's swinging state space, 220 MB
        where all three take 770 MB). Stamp 2 * epoch marks a state reached by the search,
        2 * epoch + 1 one it has expanded. The arrays are taken after they are grown: one
        read before this call may be too small for the search (the kernels refuse it)."""
        if len(self.stamp) < states:
            self.stamp = np.zeros(states, dtype=np.uint16)
            self.epoch = 0
        if costs and len(self.g) < states:
            self.g = np.empty(states, dtype=np.float32)  # read only where this search's stamps say it wrote
            self.move = np.empty(states, dtype=np.uint8)
        self.epoch += 1
        if 2 * self.epoch + 1 > np.iinfo(np.uint16).max:
            self.stamp[:] = 0
            self.epoch = 1
        return (self.g, self.move, self.stamp, self.epoch) if costs else (self.stamp, self.epoch)


@numba.njit(cache=True)
def _push(heap, size, key, val):
    """Add (key, val) to the binary min-heap `heap` (N, 2) of `size` entries; the new size.
    A record holds its key and its state side by side (a state index is exact in a float64
    below 2^53), so a sift step reads one cache line, and the entry moves into the hole left
    by the parents it passes (the order of equal keys is that of a swap-based heap)."""
    i = size
    while i > 0:
        parent = (i - 1) // 2
        if heap[parent, 0] <= key:
            break
        heap[i, 0], heap[i, 1] = heap[parent, 0], heap[parent, 1]
        i = parent
    heap[i, 0], heap[i, 1] = key, val
    return size + 1


@numba.njit(cache=True)
def _pop(heap, size):
    """The smallest (key, val) of the heap and its new size."""
    key, val = heap[0, 0], heap[0, 1]
    size -= 1
    last_key, last_val = heap[size, 0], heap[size, 1]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and heap[child + 1, 0] < heap[child, 0]:
            child += 1
        if not heap[child, 0] < last_key:
            break
        heap[i, 0], heap[i, 1] = heap[child, 0], heap[child, 1]
        i = child
    heap[i, 0], heap[i, 1] = last_key, last_val
    return key, np.int64(val), size


@numba.njit(cache=True)
def _grown(a):
    """A heap or a flood's stack at twice the capacity (they grow with the search, not the
    lattice)."""
    bigger = np.empty((2 * a.shape[0],) + a.shape[1:], dtype=a.dtype)
    bigger[: a.shape[0]] = a
    return bigger


@numba.njit(cache=True, inline="always")
def _sweeps_clear(sweep_a, sweep_b, k, ma, ja, mb, jb, t, iy, ix):
    """Does move k (a swing of robot a or b, or no swing) clear its sweep at (t, iy, ix)?"""
    if _DA[k] != 0 and sweep_a.shape[0] > 0:
        return sweep_a[min(ma, ja), t, iy, ix] != 0
    if _DB[k] != 0 and sweep_b.shape[0] > 0:
        return sweep_b[min(mb, jb), t, iy, ix] != 0
    return True


@numba.njit(cache=True)
def cost_to_go(free, goal_x, goal_y, goal_radius, x0, y0, step, yaw_step, yaw_radius):
    """(T, Y, X) float32: the cost of the cheapest path through `free` cells (planar moves
    and yaw steps, costed as in `astar`) from each cell to one within `goal_radius` of
    the goal point; inf where there is none. With a (1, Y, X) mask it is the planar
    distance through the cells free at some yaw."""
    nt, ny, nx = free.shape
    plane = ny * nx
    dist = np.full((nt, ny, nx), np.inf, dtype=np.float32)
    heap = np.empty((1 << 14, 2))
    size = 0
    for t in range(nt):
        for iy in range(ny):
            for ix in range(nx):
                px, py = x0 + ix * step, y0 + iy * step
                if free[t, iy, ix] and (px - goal_x) ** 2 + (py - goal_y) ** 2 <= goal_radius * goal_radius:
                    dist[t, iy, ix] = 0.0
                    if size >= heap.shape[0]:
                        heap = _grown(heap)
                    size = _push(heap, size, 0.0, t * plane + iy * nx + ix)
    moves = 10 if nt > 1 else 8
    costs = np.array(
        [
            step,
            step,
            step,
            step,
            step * 1.41421356,
            step * 1.41421356,
            step * 1.41421356,
            step * 1.41421356,
            yaw_radius * yaw_step,
            yaw_radius * yaw_step,
        ]
    )
    while size > 0:
        d, cur, size = _pop(heap, size)
        t, iy, ix = cur // plane, (cur // nx) % ny, cur % nx
        if d > dist[t, iy, ix]:
            continue
        for k in range(moves):
            jx, jy, jt = ix + _DX[k], iy + _DY[k], (t + _DT[k]) % nt
            if jx < 0 or jy < 0 or jx >= nx or jy >= ny or not free[jt, jy, jx]:
                continue
            nd = np.float32(d + costs[k])  # the key is the stored value, so the pop test above is exact
            if nd < dist[jt, jy, jx]:
                dist[jt, jy, jx] = nd
                if size >= heap.shape[0]:
                    heap = _grown(heap)
                size = _push(heap, size, nd, jt * plane + jy * nx + jx)
    return dist


@numba.njit(cache=True)
def astar(modes_a, modes_b, allowed, swing_a, swing_b, sweep_a, sweep_b, start, h_cell, h_plane, step, yaw_step, yaw_radius, g, move, stamp, epoch):
    """Flat state indices of a path from `start` (t, iy, ix, mode_a, mode_b) to a goal
    cell, or an empty array. `modes_a`/`modes_b` (K, T, Y, X) are the robots' per-mode
    masks, each within the object's own (cspace.py builds every base mask from the
    object's; the object alone searches with its mask as both), `allowed` (Ka, Kb) the
    mode pairs that keep the bases apart, `swing_a[m]`/`swing_b[m]` the cost of swinging
    between modes m and m + 1, `sweep_a[m]`/`sweep_b[m]` (T, Y, X) the cells where that
    swing clears all the way (NO_SWEEPS: every swing whose end is free); the heuristic is the larger of `h_cell` (T, Y, X) and
    `h_plane` (Y, X), lower bounds on the cost to go, `h_plane` a planar distance to the
    goal disc (0 on its cells, which end the search); `g`, `move`, `stamp` and `epoch`
    come from a Workspace. A state index is
    ((mode_a * Kb + mode_b) * T + t) * Y * X + iy * X + ix."""
    ka, nt, ny, nx = modes_a.shape
    kb = modes_b.shape[0]
    plane = ny * nx
    layer = nt * plane
    if min(g.shape[0], move.shape[0], stamp.shape[0]) < ka * kb * layer:
        raise ValueError("astar: the workspace's arrays are smaller than the state space")
    seen, done = np.uint16(2 * epoch), np.uint16(2 * epoch + 1)
    heap = np.empty((1 << 16, 2))
    empty = np.empty(0, dtype=np.int64)
    t0, y0i, x0i, a0, b0 = start
    if not (modes_a[a0, t0, y0i, x0i] and modes_b[b0, t0, y0i, x0i] and allowed[a0, b0]):
        return empty
    h0 = max(h_cell[t0, y0i, x0i], h_plane[y0i, x0i])
    if not np.isfinite(h0):
        return empty
    s = ((a0 * kb + b0) * nt + t0) * plane + y0i * nx + x0i
    g[s], move[s], stamp[s] = 0.0, _START, seen
    size = _push(heap, 0, h0, s)
    weight = 1.0 + _TIE
    diagonal = step * 1.41421356
    costs = np.array(
        [step, step, step, step, diagonal, diagonal, diagonal, diagonal, yaw_radius * yaw_step, yaw_radius * yaw_step, 0.0, 0.0, 0.0, 0.0]
    )
    while size > 0:
        _, cur, size = _pop(heap, size)
        if stamp[cur] == done:
            continue
        stamp[cur] = done
        pair = cur // layer
        ma, mb = pair // kb, pair % kb
        t = (cur // plane) % nt
        iy = (cur // nx) % ny
        ix = cur % nx
        if h_plane[iy, ix] == 0.0:
            return _path(cur, move, nt, ny, nx, kb)
        for k in range(14):
            jx, jy, jt, ja, jb = ix + _DX[k], iy + _DY[k], (t + _DT[k]) % nt, ma + _DA[k], mb + _DB[k]
            if jx < 0 or jy < 0 or jx >= nx or jy >= ny or ja < 0 or jb < 0 or ja >= ka or jb >= kb:
                continue
            nxt = ((ja * kb + jb) * nt + jt) * plane + jy * nx + jx
            # cheapest test first: the state's stamp, then the masks, the sweeps (swings only), the heuristic
            if stamp[nxt] == done or not (modes_a[ja, jt, jy, jx] and modes_b[jb, jt, jy, jx] and allowed[ja, jb]):
                continue
            if not _sweeps_clear(sweep_a, sweep_b, k, ma, ja, mb, jb, t, iy, ix):
                continue
            h = max(h_cell[jt, jy, jx], h_plane[jy, jx])
            if not np.isfinite(h):
                continue
            cost = costs[k]
            if _DA[k] != 0:
                cost = swing_a[min(ma, ja)]
            elif _DB[k] != 0:
                cost = swing_b[min(mb, jb)]
            cand = g[cur] + cost
            if stamp[nxt] != seen or cand < g[nxt]:
                g[nxt], move[nxt], stamp[nxt] = cand, k, seen
                if size >= heap.shape[0]:
                    heap = _grown(heap)
                size = _push(heap, size, cand + h * weight, nxt)
    return empty


@numba.njit(cache=True)
def reachable(modes_a, modes_b, allowed, sweep_a, sweep_b, start, h_cell, h_plane, stamp, epoch):
    """Does `astar` with these arguments find a path? The same states (those the heuristic
    can get to the goal), moves and goal test, visited depth first, each once: a state's
    free neighbours are marked when seen and the one with the smallest heuristic is taken
    next. `stamp` and `epoch` come from a Workspace (stamp 2 * epoch marks a seen state)."""
    ka, nt, ny, nx = modes_a.shape
    kb = modes_b.shape[0]
    plane = ny * nx
    layer = nt * plane
    if stamp.shape[0] < ka * kb * layer:
        raise ValueError("reachable: the workspace's stamps are fewer than the states")
    seen = np.uint16(2 * epoch)
    t0, y0i, x0i, a0, b0 = start
    if not (modes_a[a0, t0, y0i, x0i] and modes_b[b0, t0, y0i, x0i] and allowed[a0, b0]):
        return False
    if not np.isfinite(max(h_cell[t0, y0i, x0i], h_plane[y0i, x0i])):
        return False
    stack = np.empty(1 << 16, dtype=np.int64)
    s = ((a0 * kb + b0) * nt + t0) * plane + y0i * nx + x0i
    stamp[s], stack[0], size = seen, s, 1
    found = np.empty(14, dtype=np.int64)
    found_h = np.empty(14)
    while size > 0:
        size -= 1
        cur = stack[size]
        pair = cur // layer
        ma, mb = pair // kb, pair % kb
        t = (cur // plane) % nt
        iy = (cur // nx) % ny
        ix = cur % nx
        if h_plane[iy, ix] == 0.0:
            return True
        n = 0
        for k in range(14):
            jx, jy, jt, ja, jb = ix + _DX[k], iy + _DY[k], (t + _DT[k]) % nt, ma + _DA[k], mb + _DB[k]
            if jx < 0 or jy < 0 or jx >= nx or jy >= ny or ja < 0 or jb < 0 or ja >= ka or jb >= kb:
                continue
            nxt = ((ja * kb + jb) * nt + jt) * plane + jy * nx + jx
            if stamp[nxt] == seen or not (modes_a[ja, jt, jy, jx] and modes_b[jb, jt, jy, jx] and allowed[ja, jb]):
                continue
            if not _sweeps_clear(sweep_a, sweep_b, k, ma, ja, mb, jb, t, iy, ix):
                continue
            h = max(h_cell[jt, jy, jx], h_plane[jy, jx])
            if not np.isfinite(h):
                continue
            stamp[nxt] = seen
            # insertion by decreasing heuristic: the nearest to the goal is pushed last, taken first
            m = n
            while m > 0 and found_h[m - 1] < h:
                found[m], found_h[m] = found[m - 1], found_h[m - 1]
                m -= 1
            found[m], found_h[m] = nxt, h
            n += 1
        if size + n > stack.shape[0]:
            stack = _grown(stack)
        for m in range(n):
            stack[size] = found[m]
            size += 1
    return False


@numba.njit(cache=True)
def _path(goal, move, nt, ny, nx, kb):
    """States from the start to `goal`, walking the recorded moves backwards."""
    plane, layer = ny * nx, nt * ny * nx
    states = [goal]
    cur = goal
    while move[cur] != _START:
        k = move[cur]
        pair = cur // layer
        ma, mb = pair // kb - _DA[k], pair % kb - _DB[k]
        t = ((cur // plane) % nt - _DT[k]) % nt
        iy, ix = (cur // nx) % ny - _DY[k], cur % nx - _DX[k]
        cur = ((ma * kb + mb) * nt + t) * plane + iy * nx + ix
        states.append(cur)
    path = np.empty(len(states), dtype=np.int64)
    for k in range(len(states)):
        path[k] = states[len(states) - 1 - k]
    return path


def decode(states: np.ndarray, shape: tuple[int, int, int], modes_b: int) -> tuple[np.ndarray, ...]:
    """(t, iy, ix, mode_a, mode_b) arrays of flat state indices."""
    nt, ny, nx = shape
    pair, cell = np.divmod(states, nt * ny * nx)
    t, rem = np.divmod(cell, ny * nx)
    iy, ix = np.divmod(rem, nx)
    return t, iy, ix, pair // modes_b, pair % modes_b
