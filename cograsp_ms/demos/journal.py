"""The journal of a demonstration run: what survives a kill.

Inside `--out`, `.journal/` holds `run.json` (the run's identity), one folder per
recorded episode (`s<scenario>-<k>/`: episode.h5, episode.json, result.json), written
in a staging folder and renamed, so it is whole or absent, and one `s<scenario>.json`
per finished scenario. A run started again with the same command skips what is there;
the trajectory files are assembled from it at the end (files.py), then it is removed.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from cograsp_ms.dataset.store import open_run_folder
from cograsp_ms.writing import remove_stale, staging_prefix, write_json_atomic

RESULT = "result.json"


class Journal:
    def __init__(self, out: Path, identity: dict):
        self.folder, self.identity = Path(out) / ".journal", identity

    def exists(self) -> bool:
        return self.folder.exists()

    def open(self, overwrite: bool) -> None:
        """Start or continue; a journal of another run is an error unless `overwrite`."""
        open_run_folder(self.folder, self.identity, overwrite)

    def episode_folder(self, scenario: int, k: int) -> Path:
        return self.folder / f"s{scenario:06d}-{k:03d}"

    def result(self, scenario: int, k: int) -> dict | None:
        """The result of a recorded episode, None if it is not in the journal."""
        path = self.episode_folder(scenario, k) / RESULT
        return json.loads(path.read_text()) if path.exists() else None

    def add_episode(self, scenario: int, k: int, record) -> dict:
        """`record(folder)` writes an episode into a staging folder and returns its result;
        the folder then takes its place in the journal."""
        target = self.episode_folder(scenario, k)
        remove_stale(target, "recording")
        staging = Path(tempfile.mkdtemp(prefix=staging_prefix(target, "recording"), dir=self.folder))
        try:
            result = record(staging)
            write_json_atomic(staging / RESULT, result)
            os.replace(staging, target)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
        return result

    def scenario_done(self, scenario: int) -> int | None:
        """Episodes of a finished scenario, None while it is not finished."""
        path = self.folder / f"s{scenario:06d}.json"
        return json.loads(path.read_text())["episodes"] if path.exists() else None

    def finish_scenario(self, scenario: int, episodes: int) -> None:
        write_json_atomic(self.folder / f"s{scenario:06d}.json", {"episodes": episodes})

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)
