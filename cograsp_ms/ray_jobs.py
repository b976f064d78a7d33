"""Per-scenario jobs on Ray, beside the local process pools (worker_pool.py): `generate`,
`evaluate` and `demos` run the same pure per-scenario functions either way and get the
same results.

`RaySession` joins a running cluster (`--ray HOST:PORT`, started with `ray start --head
--port PORT` and `ray start --address HOST:PORT` on the other machines) or starts a local
instance (`--ray` alone), and leaves Ray as it found it. `finished` yields results as tasks
end and cancels the rest if the caller stops early (an error, a Ctrl-C). A task whose
worker process dies is run again (Ray's `max_retries`, TASK_RETRIES), so a killed worker
costs the run that task's time, not its result. The writer stays in the calling process;
a task writes files only where its function does (videos, the demos' episode journal),
which across machines needs the output folder on a shared file system.
"""

from __future__ import annotations

import socket

from cograsp_ms.specs import SpecError

TASK_RETRIES = 3
RAY_PROBE_S = 5.0


def check_address(address: str, flag: str = "--ray") -> None:
    """A SpecError unless something accepts connections at HOST:PORT within RAY_PROBE_S
    (ray.init itself waits on an address that does not answer, printing warnings)."""
    if address == "auto":  # Ray's own lookup (RAY_ADDRESS, or the cluster started on this machine)
        return
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SpecError(f"{flag} {address}: expected HOST:PORT of a running Ray cluster's head (e.g. 10.0.0.5:6379)")
    try:
        socket.create_connection((host, int(port)), timeout=RAY_PROBE_S).close()
    except OSError as err:
        raise SpecError(
            f"{flag} {address}: no Ray cluster answers there ({err.strerror or type(err).__name__}); "
            "start one with `ray start --head --port PORT`, or pass --ray alone for a local instance"
        ) from None


def address_of(flag_value: str | None) -> str | None:
    """The cluster address of a `--ray [ADDRESS]` flag's value ("local" when given alone):
    None for a local instance, checked to answer otherwise."""
    if flag_value in (None, "local"):
        return None
    check_address(flag_value)
    return flag_value


class RaySession:
    """Ray for one run: a local instance with `cpus` CPUs (`address` None) or the cluster at
    `address`; shut down at `close` only if this session started it."""

    def __init__(self, cpus: int | None, address: str | None):
        import ray

        self.ray, self.started = ray, not ray.is_initialized()
        if self.started:
            # "local": a new instance even where `ray start` left one (ray.init(None) would join it)
            where = dict(address="local", num_cpus=cpus, include_dashboard=False) if address is None else dict(address=address)
            ray.init(log_to_driver=False, logging_level="ERROR", **where)

    def task(self, function, cpus: float = 1):
        """`function` as a Ray task taking `cpus` CPUs, run again if its worker dies."""
        return self.ray.remote(num_cpus=cpus, max_retries=TASK_RETRIES)(function)

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()

    def __enter__(self) -> RaySession:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def results(function, jobs: dict, cpus: int | None, address: str | None):
    """(key, function(*args)) of `jobs` {key: args} as Ray tasks finish, in a session of its own."""
    with RaySession(cpus, address) as session:
        task = session.task(function)
        yield from finished(session.ray, {task.remote(*args): key for key, args in jobs.items()})


def finished(ray, pending: dict, cancellable=lambda key: True):
    """(key, result) of `pending` {object ref: key} as tasks finish; the tasks left whose
    key is `cancellable` (an actor's are not: kill the actor) are cancelled if the caller
    stops early."""
    try:
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                key = pending.pop(ref)
                yield key, ray.get(ref)
    finally:
        for ref, key in pending.items():
            if cancellable(key):
                ray.cancel(ref, force=True)
