"""Backends that run the per-scenario functions: a local process pool or Ray.

Both run the same two functions of record.py on the same jobs and stream
(index, kind, payload) back to the one writer as results finish: `label_record` on
`workers` processes that import only the planner, and `MapRenderer.render` on one
rendering process (a Ray actor on a cluster) that keeps its simulated scene between
scenarios. Rendering is about a second per scenario against ten of labelling, so one
renderer keeps up with many labellers.
"""

from __future__ import annotations

import socket

from cograsp_ms import worker_pool
from cograsp_ms.dataset.record import MapRenderer, label_record
from cograsp_ms.specs import SpecError

_renderer: MapRenderer | None = None


def _start_renderer(size: int) -> None:
    global _renderer
    _renderer = MapRenderer(size)


def _render(entry, seed: int):
    return _renderer.render(entry, seed)


class ProcessPool:
    """`workers` labelling processes and one rendering process (worker_pool.py: spawned, and
    gone with the run on a Ctrl-C, an error or the parent's death)."""

    name = "process pool"

    def __init__(self, workers: int):
        self.workers = workers

    def close(self) -> None:
        pass

    def results(self, jobs: dict, config, map_size: int, seed: int):
        labels = worker_pool.start(self.workers)
        maps = worker_pool.start(1, initializer=_start_renderer, initargs=(map_size,))
        pending = {labels.submit(label_record, entry, config): (i, "label") for i, entry in jobs.items()}
        pending.update({maps.submit(_render, entry, seed): (i, "map") for i, entry in jobs.items()})
        for (index, kind), payload in worker_pool.as_finished(pending, [labels, maps]):
            yield index, kind, payload


class _RenderActor:
    def __init__(self, size: int):
        self.renderer = MapRenderer(size)

    def render(self, entry, seed: int):
        return self.renderer.render(entry, seed)


RAY_PROBE_S = 5.0


def check_ray_address(address: str, flag: str = "--ray") -> None:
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


class RayCluster:
    """Ray: a local instance (`address=None`, `workers` CPUs) or a running cluster."""

    name = "ray"

    def __init__(self, workers: int, address: str | None):
        import ray

        self.ray, self.started = ray, not ray.is_initialized()
        if self.started:
            local = dict(num_cpus=workers, include_dashboard=False) if address is None else {}
            ray.init(address=address, log_to_driver=False, logging_level="ERROR", **local)

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()

    def results(self, jobs: dict, config, map_size: int, seed: int):
        ray = self.ray
        label = ray.remote(num_cpus=1)(label_record)
        actor = ray.remote(num_cpus=0)(_RenderActor).remote(map_size)
        pending = {label.remote(entry, config): (i, "label") for i, entry in jobs.items()}
        pending.update({actor.render.remote(entry, seed): (i, "map") for i, entry in jobs.items()})
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    index, kind = pending.pop(ref)
                    yield index, kind, ray.get(ref)
        finally:
            for ref, (_, kind) in pending.items():
                if kind == "label":
                    ray.cancel(ref, force=True)
            ray.kill(actor)
