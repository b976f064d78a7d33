"""Progress bars for long commands: drawn only on an interactive terminal, never with --json."""

from __future__ import annotations

import sys
from contextlib import contextmanager


def tqdm_bar(desc: str, unit: str = "scenario"):
    """A tqdm bar (imported only when one is drawn)."""
    from tqdm import tqdm

    return tqdm(desc=desc, unit=unit)


@contextmanager
def terminal_progress(quiet: bool, make):
    """Yields `make()` (a bar with a `close`) when stderr is a terminal and not `quiet`,
    else None; the bar is closed however the work ends."""
    if quiet or not sys.stderr.isatty():
        yield None
        return
    bar = make()
    try:
        yield bar
    finally:
        bar.close()
