"""Episodes of an evaluation, streamed to a JSONL file so a killed run resumes.

Line 1 is a header: format tag, the settings that make episodes comparable (split and
its hash, policies, model hash, k, seed, plan budget) and the provenance of the run that
started the file. Every further line is one finished (scenario, policy) episode, appended
and flushed to disk as soon as it is done, with the commit that computed it. A kill can
only cut the last line short; opening the file drops such a line, so the same command
continues with the scenarios not yet done, and a report can be rebuilt from the file at
any time. A file of other settings is refused, not mixed.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from cograsp_ms.errors import InputError
from cograsp_ms.writing import json_text

FORMAT = "cograsp-evaluation-episodes"
VERSION = 1


def read_episodes(path: str | Path) -> tuple[dict, list[dict], int]:
    """(header, complete episodes, byte length of the complete part) of an episodes file."""
    data = Path(path).read_bytes()
    lines, end = [], 0
    for line in data.splitlines(keepends=True):
        if not line.endswith(b"\n"):
            break  # cut short by a kill
        try:
            lines.append(json.loads(line))
        except json.JSONDecodeError:
            break
        end += len(line)
    if not lines or lines[0].get("format") != FORMAT:
        raise InputError(f"{path}: not an evaluation episodes file (no {FORMAT!r} header)")
    if lines[0].get("version") != VERSION:
        raise InputError(f"{path}: episodes file version {lines[0].get('version')!r}, this code reads version {VERSION}")
    return lines[0], lines[1:], end


class EpisodeStore:
    """Opens (or starts) `path` for `settings`; `done` holds the (index, policy) pairs on file."""

    def __init__(self, path: str | Path, settings: dict, provenance: dict):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists():
            header, self.episodes, end = read_episodes(self.path)
            if header["settings"] != settings:
                changed = sorted(k for k in {*settings, *header["settings"]} if settings.get(k) != header["settings"].get(k))
                raise InputError(
                    f"--out {self.path.parent}: {self.path.name} holds an evaluation with other settings "
                    f"({', '.join(changed)}); choose another --out or delete it"
                )
            with open(self.path, "r+b") as f:
                f.truncate(end)
        else:
            self.episodes = []
            self._write({"format": FORMAT, "version": VERSION, "settings": settings, "provenance": provenance}, "xb")
        self.done = {(e["index"], e["policy"]) for e in self.episodes}

    def append(self, episode: dict) -> None:
        self._write(episode, "ab")
        self.episodes.append(episode)
        self.done.add((episode["index"], episode["policy"]))

    def _write(self, record: dict, mode: str) -> None:
        with open(self.path, mode) as f:
            f.write((json_text(record) + "\n").encode())
            f.flush()
            os.fsync(f.fileno())
