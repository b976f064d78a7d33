"""The console script as a user runs it."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

CLI = str(Path(sys.executable).with_name("cograsp"))
"""The console script installed beside the interpreter running the tests."""


def run(*args, timeout=600, **kw):
    return subprocess.run([CLI, *args], capture_output=True, text=True, timeout=timeout, **kw)


def test_help_lists_subcommands():
    out = run("--help")
    assert out.returncode == 0 and "demo" in out.stdout


@pytest.mark.slow
def test_demo_writes_video_and_summary(tmp_path):
    out_dir = tmp_path / "demo"
    # a guard against a hang, not a timing (beside the rest of the suite on 2 cores the full-size demo took over 600 s);
    # a small video: the full-size one is `make demo`
    out = run("demo", "--out", str(out_dir), "--video-size", "320x192", "--video-fps", "5", "--json", timeout=1800)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["success"] is True and result["reason"] == "ok"
    video = Path(result["video"])
    assert video.is_file() and video.stat().st_size > 10_000
    assert json.loads((out_dir / "summary.json").read_text()) == result
    assert {"version", "git_commit", "scenario", "planner_config"} <= result["provenance"].keys()
    # nothing half-written is left behind
    assert sorted(p.name for p in out_dir.iterdir()) == sorted([video.name, "summary.json", "summary.png"])
