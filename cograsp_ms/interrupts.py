"""Telling a real Ctrl-C from a KeyboardInterrupt (or SystemExit) that user code raises.

A user's policy is untrusted code: whatever it raises is recorded as that scenario's
`policy_error` and the run goes on. A Ctrl-C must still end the run, yet it also arrives
as a KeyboardInterrupt wherever the interpreter happens to be, policy code included. So
`install` wraps the SIGINT handler to note that the signal came; `received()` says so.
"""

from __future__ import annotations

import signal

_received = False


def install() -> None:
    """Note every SIGINT before the current handler runs (nothing where SIGINT is ignored)."""
    previous = signal.getsignal(signal.SIGINT)
    if previous in (signal.SIG_IGN, None) or getattr(previous, "_notes_ctrl_c", False):
        return

    def noting(signum, frame):
        global _received
        _received = True
        if callable(previous):
            previous(signum, frame)
        else:
            raise KeyboardInterrupt

    noting._notes_ctrl_c = True
    try:
        signal.signal(signal.SIGINT, noting)
    except ValueError:  # not the main thread: signals are not ours to handle there
        pass


def received() -> bool:
    return _received
