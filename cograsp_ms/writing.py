"""Output files: checked before any work, written atomically, with the user's umask.

A reader never sees a half-written output. Temporary files and staging folders are
named after their target (`.NAME.tmp-<pid>-<random>`, `.NAME.recording-<pid>-<random>`)
so that the next run writing that target can remove what a killed run left behind.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from contextlib import contextmanager, suppress
from functools import lru_cache
from pathlib import Path

from cograsp_ms.errors import InputError


class OutputError(InputError):
    """An output path cannot be written; the message names the argument and the path."""


@lru_cache(maxsize=1)
def umask() -> int:
    """The process umask, read without changing it where Linux allows (other threads
    may create files meanwhile); otherwise set and restored once."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process
    return True


def _stem(target: Path, kind: str) -> str:
    return f".{target.name}.{kind}-"


def remove_stale(target: Path, kind: str) -> None:
    """Remove the temporary files (or staging folders) of `target` whose process is gone:
    the leftovers of a killed run."""
    stem = _stem(target, kind)
    try:
        entries = [p for p in target.parent.iterdir() if p.name.startswith(stem)]
    except OSError:
        return
    for leftover in entries:
        pid = leftover.name[len(stem) :].split("-", 1)[0]
        if not pid.isdigit() or _alive(int(pid)):
            continue
        if leftover.is_dir() and not leftover.is_symlink():
            shutil.rmtree(leftover, ignore_errors=True)
        else:
            with suppress(OSError):  # e.g. someone else's, in a shared folder
                leftover.unlink(missing_ok=True)


def staging_prefix(target: Path, kind: str) -> str:
    """Prefix for `tempfile.mkstemp`/`mkdtemp` beside `target`, recognised by `remove_stale`."""
    return f"{_stem(target, kind)}{os.getpid()}-"


def _nearest_existing(path: Path) -> Path:
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def check_output(path: str | Path, flag: str, folder: bool = False) -> None:
    """Raise OutputError unless `path` can be written as a file (or, with `folder`, used as
    an output folder): called before any work, so a bad path costs nothing."""
    try:
        problem = _output_problem(Path(path), folder)
    except OSError as err:
        problem = f"cannot access it ({err.strerror or err})"
    if problem is not None:
        raise OutputError(f"{flag} {path}: {problem}")


def _output_problem(path: Path, folder: bool) -> str | None:
    if folder and path.exists() and not path.is_dir():
        return "is a file, expected a folder"
    if not folder and path.is_dir():
        return "is a folder, expected a file name"
    base = _nearest_existing(path if folder else path.parent)
    if not base.is_dir():
        return f"{base} is a file, not a folder"
    try:  # the one test that is right for root, ACLs and read-only mounts alike
        fd, probe = tempfile.mkstemp(dir=base, prefix=staging_prefix(path, "tmp"))
    except OSError as err:
        return f"cannot write in {base} ({err.strerror or err})"
    os.close(fd)
    os.unlink(probe)
    return None


@contextmanager
def atomic_output(path: str | Path):
    """Yields a temporary path beside `path`; on success it replaces `path` (mode per the
    umask, as a plain `open` would give), on failure it is removed and `path` is untouched."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(path, "tmp")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=staging_prefix(path, "tmp"), suffix=path.suffix)
    os.close(fd)
    try:
        os.chmod(tmp, 0o666 & ~umask())
        yield tmp
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def json_safe(data):
    """`data` with every non-finite float replaced by None (JSON has no NaN or inf) and
    tuples as lists; anything else unchanged."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {key: json_safe(value) for key, value in data.items()}
    if isinstance(data, (list, tuple)):
        return [json_safe(value) for value in data]
    return data


def json_text(data) -> str:
    """Strict JSON (NaN and inf become null)."""
    return json.dumps(json_safe(data), allow_nan=False)


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_output(path) as tmp:
        Path(tmp).write_text(text)


def write_json_atomic(path: str | Path, data) -> None:
    write_text_atomic(path, json_text(data))
