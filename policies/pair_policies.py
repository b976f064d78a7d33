"""Grasp-pair policies: which candidate pairs of a scenario to try, best first.

The interface is one method. A policy gets a `PairQuery` (the scenario, its grasp
candidates, the env's observation with the rendered top-down map, a seed, and a counted
planner) and returns an iterable of ordered pairs (i, j), robot 0 taking candidate i.
The evaluation protocol plans and executes them in that order and stops at the first
physical success, so an iterable may be lazy and endless orders are fine. A policy with
`until_success = True` is walked until it succeeds (bounded by the evaluation's plan
budget) instead of for k attempts: brute force is judged by what it costs, not by k.

Your own policy is any importable class with `name` and `order(query)`, built without
arguments, given to `cograsp evaluate --policy MODULE:CLASS`:

    class Widest:
        name = "widest"

        def order(self, query):
            xy = np.array([c.base_pose[:2] for c in query.candidates])
            return sorted(query.pairs(), key=lambda p: -np.linalg.norm(xy[p[0]] - xy[p[1]]))

Nothing here imports torch or the simulator until a CE policy ranks (issue 14's
demonstration datasets reuse these policies in planner-only processes).
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable, Iterable
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Protocol

import numpy as np

from cograsp_ms.errors import InputError

BUNDLED_MODEL = Path(__file__).resolve().parent.parent / "assets" / "models" / "ce_twin-free_radial_128.pt"
NAMES = ("ce", "ce_screened", "random", "brute_force", "oracle")
MODEL_POLICIES = ("ce", "ce_screened")
"""The policies that rank with a CE checkpoint (`--model`)."""


class PairQuery:
    """One scenario as a policy sees it. `plan(i, j)` is the planner behind the protocol:
    calls are counted and cached (per unordered pair), so a policy that plans to decide
    pays for it in the evaluation's planner calls and seconds, and the protocol does not
    plan a pair twice."""

    def __init__(self, scenario, candidates, seed, render_map: Callable[[], np.ndarray], planner):
        self.scenario, self.candidates, self.seed = scenario, candidates, seed
        self._render_map, self._planner = render_map, planner
        self.planner_calls, self.plan_seconds = 0, 0.0
        self.observation_seconds, self.observation_cpu_seconds = 0.0, 0.0
        self._plans: dict[tuple[int, int], tuple] = {}

    @cached_property
    def observation(self) -> dict:
        """{"map": (H, W, 3) uint8}: the task's map_camera image, rendered on first use
        (`observation_seconds`: the environment's time, not the policy's)."""
        start, cpu = time.perf_counter(), time.process_time()
        image = self._render_map()
        self.observation_seconds, self.observation_cpu_seconds = time.perf_counter() - start, time.process_time() - cpu
        return {"map": image}

    def pairs(self) -> list[tuple[int, int]]:
        """Every unordered pair (i < j) of candidates on different handles, in index order."""
        handles = np.array([c.handle for c in self.candidates])
        i, j = np.triu_indices(len(handles), 1)
        keep = handles[i] != handles[j]
        return list(zip(i[keep].tolist(), j[keep].tolist()))

    def screen(self, i: int, j: int):
        """The planner's verdict on the pair before any search of it (TransportPlanner.screen:
        a Reason, or None if it may be feasible). Its single-robot searches are shared with
        the planner's later `plan` calls; their time counts as the caller's (a policy's)."""
        return self._planner.screen(i, j)

    def plan(self, i: int, j: int):
        """(Plan or None, Reason) of the ordered pair."""
        key = (min(i, j), max(i, j))
        if key not in self._plans:
            start = time.perf_counter()
            self._plans[key] = self._planner.plan(*key)
            self.plan_seconds += time.perf_counter() - start
            self.planner_calls += 1
        plan, reason = self._plans[key]
        return (plan.swapped() if plan is not None and i > j else plan), reason


class PairPolicy(Protocol):
    name: str

    def order(self, query: PairQuery) -> Iterable[tuple[int, int]]: ...


class RandomPolicy:
    """Distinct unordered pairs drawn uniformly (the paper's random baseline), from the
    query's seed: the same evaluation seed gives the same draws."""

    name = "random"

    def order(self, query):
        pairs = query.pairs()
        return [pairs[k] for k in np.random.default_rng(query.seed).permutation(len(pairs))]


class BruteForcePolicy:
    """Pairs in index order, planned one after the other until one carries the object."""

    name = "brute_force"
    until_success = True

    def order(self, query):
        return query.pairs()


class OraclePolicy:
    """The planner's feasible pairs in index order: every pair is planned first (an upper
    bound on what a ranking can do for the planner, at the full labelling cost)."""

    name = "oracle"

    def order(self, query):
        return [p for p in query.pairs() if query.plan(*p)[0] is not None]


class CEPolicy:
    """The CE model's ranking (ranking.py: mean of A_ij and A_ji, distinct pairs)."""

    name = "ce"

    def __init__(self, model: str | Path = BUNDLED_MODEL):
        self.model = _model(str(model))  # loaded once per process, before any episode's clock runs

    def order(self, query):
        import torch

        from cograsp_ms.ce.ranking import rank
        from cograsp_ms.dataset.record import model_inputs

        V, G, handle = model_inputs(query.scenario, query.candidates)
        image = torch.from_numpy(np.ascontiguousarray(query.observation["map"])).permute(2, 0, 1)
        with torch.inference_mode():
            return rank(self.model, image, torch.from_numpy(V), torch.from_numpy(G), torch.from_numpy(handle))


class ScreenedCEPolicy(CEPolicy):
    """The CE ranking without the pairs the planner's screens rule out (reasons.SCREENS):
    other handle, bases apart, grasps that hold, and each candidate able to carry the
    object alone. The last costs one search per candidate (m, not m^2), run lazily as the
    ranking is walked; in a tight scene it spares the attempts a plain ranking spends on
    candidates that cannot even carry their own end through the door."""

    name = "ce_screened"

    def order(self, query):
        return (pair for pair in super().order(query) if query.screen(*pair) is None)


@lru_cache(maxsize=2)
def _model(path: str):
    from cograsp_ms.ce.checkpoint import load_model

    return load_model(path)[0]


def load_policy(spec: str, model: str | Path | None = None, flag: str = "--policy") -> PairPolicy:
    """A policy by name (NAMES) or MODULE:CLASS; InputError naming
    `flag` when it cannot be made. `model` is the CE checkpoint (default: the bundled one)."""
    if spec in MODEL_POLICIES:
        ranker = CEPolicy if spec == "ce" else ScreenedCEPolicy
        return ranker(model or BUNDLED_MODEL)  # a bad checkpoint raises CheckpointError here, before any work
    builtin = {"random": RandomPolicy, "brute_force": BruteForcePolicy, "oracle": OraclePolicy}
    if spec in builtin:
        return builtin[spec]()
    module, _, cls = spec.partition(":")
    if not module or not cls:
        raise InputError(f"{flag} {spec}: expected one of {', '.join(NAMES)} or MODULE:CLASS")
    try:
        policy = getattr(importlib.import_module(module), cls)()
    except (Exception, SystemExit) as err:  # an import error, a missing class, a failing or exiting constructor: the user's input
        raise InputError(f"{flag} {spec}: cannot make the policy ({type(err).__name__}: {err})") from None
    if not callable(getattr(policy, "order", None)) or not isinstance(getattr(policy, "name", None), str):
        raise InputError(f"{flag} {spec}: a pair policy needs a `name` string and an `order(query)` method")
    return policy
