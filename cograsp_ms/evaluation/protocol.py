"""The evaluation protocol of one scenario under one policy, independent of the simulator.

Walk the policy's order; plan each pair (a pair the planner cannot plan is a failed
attempt, reason `plan_infeasible`, with the planner's own reason kept beside it); run each
planned pair through `execute`; stop at the first physical success or after `attempts`
pairs. success@k for every k comes from this one sequence (the first success is attempt
number <= k), and the planner calls and seconds spent until that success come with it.
Time counts the policy's own work (ranking, or planning inside the policy), planning and
execution; rendering the map observation is the environment's, not the policy's. Wall
seconds (the executor's run) come with this process's CPU seconds (everything it did for
the episode, env creation included), which a machine shared with other jobs distorts less.
"""

from __future__ import annotations

import numbers
import signal
import threading
import time
from collections.abc import Callable
from contextlib import contextmanager

from cograsp_ms import interrupts
from cograsp_ms.reasons import Reason

EXECUTION_FIELDS = (
    "task_success",
    "step_failure",
    "max_slip_m",
    "reach_min_m",
    "reach_max_m",
    "final_pos_err_m",
    "final_yaw_err_rad",
    "object_pos_err_max_m",
    "sim_seconds",
)
"""What an attempt keeps of an ExecutionResult (the rest is in the executor's own JSON)."""


def run_episode(query, policy, attempts: int, execute: Callable, timeout: float | None = None) -> dict:
    """The attempts of `policy` on `query`'s scenario, as one JSON-able episode.

    `execute(i, j, plan)` runs a planned pair and returns (ExecutionResult-like with
    `success`, `reason`, `wall_seconds` and `to_json()`, video path or None). The policy is
    untrusted: anything it raises (SystemExit and KeyboardInterrupt included, unless a real
    Ctrl-C came), a pair that is not two distinct candidate indices, or more than `timeout`
    seconds of its own time ends the episode with `policy_error` set, a failure."""
    m = len(query.candidates)
    pairs, elapsed, out, cpu, error, budget = _lazy(policy, query), 0.0, [], time.process_time(), None, timeout
    while len(out) < attempts:
        start, rendering = time.perf_counter(), query.observation_seconds
        try:
            with time_limit(budget, f"policy {policy.name}"):
                pair = next(pairs, _END)
            i, j = _checked(pair, m, policy.name) if pair is not _END else (None, None)
        except BaseException as err:  # noqa: B036 - the policy's failure is a result; a real Ctrl-C is not
            if isinstance(err, KeyboardInterrupt) and interrupts.received():
                raise
            error = str(err) if isinstance(err, PolicyError) else f"policy {policy.name}: {type(err).__name__}: {_short(str(err), 300)}"
            break
        policy_s = time.perf_counter() - start - (query.observation_seconds - rendering)
        budget = None if budget is None else budget - policy_s
        if pair is _END:
            break
        start = time.perf_counter()
        plan, planned = query.plan(i, j)
        plan_s = time.perf_counter() - start
        attempt = {"pair": [i, j], "planned": str(planned), "swings": bool(plan is not None and plan.swings), "policy_s": policy_s, "plan_s": plan_s}
        if plan is None:
            attempt.update(executed=False, success=False, reason=str(Reason.PLAN_INFEASIBLE), execute_s=0.0, video=None)
        else:
            result, video = execute(i, j, plan)
            details = result.to_json()
            attempt.update(
                executed=True,
                success=bool(result.success),
                reason=str(result.reason),
                execute_s=result.wall_seconds,
                video=video,
                **{k: details[k] for k in EXECUTION_FIELDS},
            )
        elapsed += policy_s + plan_s + attempt["execute_s"]
        attempt["elapsed_s"] = elapsed
        attempt["elapsed_cpu_s"] = time.process_time() - cpu - query.observation_cpu_seconds
        attempt["planner_calls"] = query.planner_calls
        out.append(attempt)
        if attempt["success"]:
            break
    first = next((n for n, a in enumerate(out, 1) if a["success"]), None)
    return {
        "policy": policy.name,
        "m": m,
        "attempts": out,
        "success": first is not None,
        "first_success": first,
        "policy_error": error,
        "planner_calls_to_success": out[first - 1]["planner_calls"] if first else None,
        "seconds_to_success": out[first - 1]["elapsed_s"] if first else None,
        "cpu_seconds_to_success": out[first - 1]["elapsed_cpu_s"] if first else None,
        "planner_calls": query.planner_calls,
        "seconds": elapsed,
    }


_END = object()


def _lazy(policy, query):
    """The policy's order, computed at the first `next` (so its time counts as the policy's)."""
    yield from policy.order(query)


class PolicyError(Exception):
    """What a policy did wrong, worded for the episode record."""


def _checked(pair, m: int, name: str) -> tuple[int, int]:
    """Two distinct candidate indices in range, as ints; integral values only (0.5 is not 0)."""
    try:
        values = list(pair)
    except TypeError:
        values = None
    if values is None or len(values) != 2 or not all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in values):
        raise PolicyError(f"policy {name}: expected a pair of two integer candidate indices, got {_short(pair)}")
    i, j = (int(v) for v in values)
    if not (0 <= i < m and 0 <= j < m) or i == j:
        raise PolicyError(f"policy {name}: pair {_short(pair)} is not two different candidates of 0..{m - 1}")
    return i, j


def _short(value, limit: int = 80) -> str:
    """One line of at most `limit` characters (a repr unless `value` is a string)."""
    text = " ".join((value if isinstance(value, str) else repr(value)).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


class _Timeout(BaseException):
    """Raised into the policy's code when its time is up (BaseException: a policy's own
    `except Exception` does not swallow it)."""


@contextmanager
def time_limit(seconds: float | None, what: str):
    """Stop the enclosed code after `seconds` of wall time with a PolicyError naming `what`
    (SIGALRM; the main thread only: elsewhere, and with None, no limit)."""
    if seconds is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    if seconds <= 0:
        raise PolicyError(f"{what}: used up its time limit for this scenario")

    def expire(signum, frame):
        raise _Timeout

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    except _Timeout:
        raise PolicyError(f"{what}: took longer than its time limit for this scenario") from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
