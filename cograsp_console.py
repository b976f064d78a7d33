"""The `cograsp` console script. It lives outside the `cograsp_ms` package so that it runs
before any of it (importing the package loads gymnasium and numpy, about 1 s), and it
handles Ctrl-C itself: raised inside an import, a KeyboardInterrupt need not reach the
CLI's own handling, as libraries turn it into an ImportError (numpy's compiled core) or
swallow it (trimesh's `except BaseException` around its optional imports), and so does a
ctypes callback (numba's compiler calls back into llvmlite while it compiles a kernel: the
exception is printed and ignored, and the run went on)."""

import os
import signal
import sys
import threading


def _interrupted() -> str:
    """The line `cli.main` prints for a Ctrl-C, named after the subcommand as it names it."""
    command = sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].startswith("-") else None
    return f"cograsp {command}: interrupted" if command else "cograsp: interrupted"


def _on_ctrl_c(signum, frame) -> None:
    """Inside an import, exit at once: no output is being written there (a temporary file
    that was is removed by the next run). Inside llvmlite (possibly a ctypes callback, where
    a raised exception is lost), deliver the signal again a moment later. Elsewhere a
    KeyboardInterrupt, so the work's cleanups run and `cli.main` reports it."""
    while frame is not None:
        name = frame.f_code.co_filename
        if name.startswith("<frozen importlib"):
            os.write(2, f"{_interrupted()}\n".encode())
            os._exit(130)
        if f"{os.sep}llvmlite{os.sep}" in name:
            threading.Timer(0.1, os.kill, (os.getpid(), signal.SIGINT)).start()
            return
        frame = frame.f_back
    raise KeyboardInterrupt


def main() -> int:
    """`cograsp_ms.cli.main`, with any Ctrl-C one line on stderr and exit code 130."""
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not where SIGINT is ignored (a background job)
        signal.signal(signal.SIGINT, _on_ctrl_c)
    try:
        from cograsp_ms import cli

        code = cli.main()
    except KeyboardInterrupt:  # outside cli.main's own handling: building the parser, printing the result
        print(_interrupted(), file=sys.stderr)
        code = 130
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the outcome is settled; Python's shutdown would die of it silently (-2)
    return code
