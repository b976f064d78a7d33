"""Worker processes that never outlive the run that started them.

Every long job (generation, evaluation, demonstrations) runs its per-scenario work on
fresh spawned processes. Two ways they could linger: a Ctrl-C or an error in the parent
(ProcessPoolExecutor.shutdown lets a running task finish, which can take a minute), and
the parent dying outright (SIGTERM, SIGKILL, the OOM killer), which orphans them. So each
worker ignores SIGINT (the parent, which gets it too, decides), watches its parent and exits
when the parent is gone, and `stop` kills a pool's processes at once. The journals that make
the jobs resumable are written atomically, so nothing is left half-written.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

PARENT_POLL_S = 0.25


def start(workers: int, initializer=None, initargs: tuple = ()) -> ProcessPoolExecutor:
    """`workers` spawned processes (a forked copy of a parent that has touched SAPIEN or
    numba threads is not safe) that die with this process."""
    context = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(workers, mp_context=context, initializer=_start, initargs=(os.getpid(), initializer, initargs))


def _start(parent: int, initializer, initargs) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch, args=(parent,), daemon=True, name="parent-watch").start()
    if initializer is not None:
        initializer(*initargs)


def _watch(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


def stop(executor: ProcessPoolExecutor) -> None:
    """Cancel what is queued and kill the running workers now (after a Ctrl-C or an error)."""
    processes = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.kill()
    for process in processes:
        process.join(timeout=2)


def as_finished(pending: dict, pools: list[ProcessPoolExecutor]):
    """(key, result) of `pending` {future: key} as the futures finish. The pools are shut
    down once all have finished, and stopped at once (`stop`) if the caller stops early:
    an exception, a Ctrl-C, or a generator closed before its end."""
    finished = False
    try:
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                yield pending.pop(future), future.result()
        finished = True
    finally:
        for executor in pools:
            if finished:
                executor.shutdown()
            else:
                stop(executor)
