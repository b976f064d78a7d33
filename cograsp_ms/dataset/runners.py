"""Backends that run the per-scenario functions: a local process pool or Ray.

Both run the same two functions of record.py on the same jobs and stream
(index, kind, payload) back to the one writer as results finish: `label_record` on
`workers` processes that import only the planner, and `MapRenderer.render` on one
rendering process (a Ray actor on a cluster) that keeps its simulated scene between
scenarios. Rendering is about a second per scenario against ten of labelling, so one
renderer keeps up with many labellers.
"""

from __future__ import annotations

from cograsp_ms import worker_pool
from cograsp_ms.dataset.record import MapRenderer, label_record
from cograsp_ms.ray_jobs import TASK_RETRIES, RaySession, finished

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

    def results(self, jobs: dict, config, map_size: int, seed: int, teams: int | None = None):
        labels = worker_pool.start(self.workers)
        maps = worker_pool.start(1, initializer=_start_renderer, initargs=(map_size,))
        pending = {labels.submit(label_record, entry, config, teams, seed): (i, "label") for i, entry in jobs.items()}
        pending.update({maps.submit(_render, entry, seed): (i, "map") for i, entry in jobs.items()})
        for (index, kind), payload in worker_pool.as_finished(pending, [labels, maps]):
            yield index, kind, payload


class _RenderActor:
    def __init__(self, size: int):
        self.renderer = MapRenderer(size)

    def render(self, entry, seed: int):
        return self.renderer.render(entry, seed)


class RayCluster:
    """Ray (ray_jobs.py): a local instance (`address=None`, `workers` CPUs) or a running
    cluster; label tasks run again if their worker dies, and so does the rendering actor."""

    name = "ray"

    def __init__(self, workers: int, address: str | None):
        self.session = RaySession(workers, address)

    def close(self) -> None:
        self.session.close()

    def results(self, jobs: dict, config, map_size: int, seed: int, teams: int | None = None):
        ray = self.session.ray
        label = self.session.task(label_record)
        actor = ray.remote(num_cpus=0, max_restarts=TASK_RETRIES, max_task_retries=TASK_RETRIES)(_RenderActor).remote(map_size)
        pending = {label.remote(entry, config, teams, seed): (i, "label") for i, entry in jobs.items()}
        pending.update({actor.render.remote(entry, seed): (i, "map") for i, entry in jobs.items()})
        try:
            for (index, kind), payload in finished(ray, pending, cancellable=lambda key: key[1] == "label"):
                yield index, kind, payload
        finally:
            ray.kill(actor)
