"""Where an output came from, written into every file that outlives the run.

Like ManiSkill's `RecordEpisode` writing `env_kwargs` and `commit_info`: labels,
trajectories, datasets and benchmark JSON say which code (package version, git commit,
dependency versions), which scenario (spec files by path and content hash) and which
planner configuration made them, so a number can be traced and a file regenerated.
No timestamps: the same inputs give the same file.
"""

from __future__ import annotations

import hashlib
import subprocess
from dataclasses import asdict, is_dataclass
from functools import lru_cache
from importlib import metadata
from pathlib import Path

DEPENDENCIES = ("mani-skill", "sapien", "torch", "toppra", "numpy", "shapely", "numba", "gymnasium")


@lru_cache(maxsize=1)
def code_info() -> dict:
    """Package version, git commit (None outside a checkout) and whether the tree is dirty."""
    from cograsp_ms import __version__

    root = Path(__file__).resolve().parent.parent
    commit, dirty = None, None
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10, check=True).stdout.strip()
        status = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=root, capture_output=True, text=True, timeout=10, check=True
        )
        dirty = bool(status.stdout.strip())
    except (OSError, subprocess.SubprocessError):
        pass
    return {"package": "cograsp-ms", "version": __version__, "git_commit": commit, "git_dirty": dirty}


@lru_cache(maxsize=1)
def source_sha256() -> str:
    """A digest of the package's Python source as it is on disk: what a cache of computed
    results keys on, so an edit (committed or not) invalidates it and a docs commit does not."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


@lru_cache(maxsize=1)
def dependency_versions() -> dict:
    versions = {}
    for name in DEPENDENCIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def scenario_info(scenario) -> dict:
    """The scenario's parameters, with each spec file named by path and content hash."""
    return {
        "scene": scenario.scene.name,
        "scene_file": scenario.scene.source,
        "scene_sha256": file_sha256(scenario.scene.source),
        "object": scenario.obj.name,
        "object_file": scenario.obj.source,
        "object_sha256": file_sha256(scenario.obj.source),
        "table": scenario.table,
        "yaw_rad": scenario.yaw,
    }


def provenance(scenario=None, planner_config=None, **extra) -> dict:
    """The provenance block of an output file."""
    out = {**code_info(), "dependencies": dependency_versions()}
    if scenario is not None:
        out["scenario"] = scenario_info(scenario)
    if planner_config is not None:
        out["planner_config"] = asdict(planner_config) if is_dataclass(planner_config) else dict(planner_config)
    out.update(extra)
    return out
