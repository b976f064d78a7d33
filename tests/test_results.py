"""Results are records (docs/results/*.json); the README's table and docs/RESULTS.md are
rendered from them, never typed."""

import json
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from cograsp_ms import record_figures, results
from cograsp_ms.stats import rate

ROOT = Path(__file__).resolve().parent.parent


def test_the_readme_table_and_the_results_page_are_what_the_records_give():
    results.render(
        check=True, folder=ROOT / "docs/results", page_path=ROOT / "docs/RESULTS.md", readme_path=ROOT / "README.md", models=ROOT / "assets/models"
    )


def _offline(hits: dict, n: int, with_feasible: int) -> dict:
    intervals = {f"top{k}": rate(h, with_feasible) for k, h in hits.items()} | {f"top{k}_all": rate(h, n) for k, h in hits.items()}
    for key in ("accuracy", "precision", "recall"):
        intervals[key] = rate(90, 100)
    intervals["f1"] = {"rate": 0.9, "ci95": [0.85, 0.93], "interval": "bootstrap over scenarios"}
    return {
        "intervals": intervals,
        "auc": 0.97,
        "average_precision": 0.8,
        "threshold": 0.5,
        "scenarios": n,
        "scenarios_without_feasible": n - with_feasible,
        "pairs": 1000,
        "feasible_pairs": 100,
    }


def _records(tmp_path: Path) -> Path:
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "paper.json").write_text((ROOT / "docs/results/paper.json").read_text())
    entry = {
        "name": "offline_x",
        "title": "Offline, novel objects",
        "kind": "offline",
        "compare": "generalization",
        "command": "cograsp evaluate-model --json",
        "commit": "abc",
        "dirty": False,
        "recorded": "2026-12-18",
        "result": _offline({1: 162, 3: 163, 5: 164}, 180, 167),
    }
    (folder / "offline_x.json").write_text(json.dumps(entry))
    return folder


def test_the_table_shows_each_rate_over_all_scenarios_with_its_wilson_interval_beside_the_paper(tmp_path):
    folder = _records(tmp_path)
    readme, models = tmp_path / "README.md", tmp_path / "models"
    models.mkdir()
    readme.write_text(f"# X\n\n{results.RESULTS_BEGIN}\nold, typed by hand\n{results.RESULTS_END}\n\nmore\n")
    with pytest.raises(results.ResultError, match="differ from"):
        results.render(check=True, folder=folder, page_path=tmp_path / "RESULTS.md", readme_path=readme, models=models)
    results.render(folder=folder, page_path=tmp_path / "RESULTS.md", readme_path=readme, models=models)
    text = readme.read_text()
    lo, hi = rate(162, 180)["ci95"]
    row = next(line for line in text.splitlines() if line.startswith("| Offline, novel objects"))
    assert f"| 180 | 90.0 [{100 * lo:.1f}, {100 * hi:.1f}] |" in row
    assert row.endswith("| 73.33 / 89.44 / 91.11 |")
    assert "old, typed by hand" not in text and text.endswith("more\n")
    page = (tmp_path / "RESULTS.md").read_text()
    assert "`cograsp evaluate-model --json`" in page and "162 of 167" in page and "162 of 180" in page
    results.render(check=True, folder=folder, page_path=tmp_path / "RESULTS.md", readme_path=readme, models=models)


def test_a_physics_record_shows_every_baseline_and_names_the_model_its_command_evaluated():
    def policy(successes: int) -> dict:
        return {"scenarios": 10, "intervals": {f"top{k}": rate(min(successes + k - 1, 10), 10) for k in (1, 3, 5)}}

    entry = {
        "kind": "physics",
        "title": "Physics, novel objects",
        "command": "cograsp evaluate --split generalization --model assets/models/ce_x.pt --baselines random brute_force --json",
        "result": {"policy": "ce", "episodes": 10, "policies": {"ce": policy(9), "random": policy(2), "brute_force": policy(8)}},
    }
    rows = results.table({"physics_x": entry}).splitlines()
    assert [r.split(" |")[0] for r in rows[2:5]] == [
        "| Physics, novel objects ([record](docs/results/physics_x.json))",
        "| ↳ random pairs, same protocol",
        "| ↳ brute force (pairs in index order, planned until one carries), same protocol",
    ]
    assert record_figures.model_of(entry) == "ce_x.pt" and record_figures.headline(entry).startswith("success@1 9 of 10 (90.0 % [")
    assert record_figures.model_of({**entry, "command": "cograsp evaluate --split generalization --json"}) is None  # the default of its day
    assert record_figures.model_of({**entry, "result": {**entry["result"], "model": "/x/ce_y.pt"}}) == "ce_y.pt"
    assert record_figures.model_of({**entry, "result": {**entry["result"], "policies": {"random": policy(2)}}}) is None


def test_a_record_names_a_paper_table_that_exists(tmp_path):
    folder = _records(tmp_path)
    entry = json.loads((folder / "offline_x.json").read_text())
    (folder / "offline_x.json").write_text(json.dumps({**entry, "compare": "table9"}))
    with pytest.raises(results.ResultError, match="offline_x.json: compare: 'table9'"):
        results.load(folder)


def _cograsp(*args, cwd):
    return subprocess.run([sys.executable, "-m", "cograsp_ms.cli", *args], cwd=cwd, capture_output=True, text=True)


def test_record_result_keeps_the_commands_json_with_its_command_line_and_refuses_what_is_not_a_result(tmp_path):
    offline = json.dumps(_offline({1: 5, 3: 6, 5: 6}, 7, 6))
    printer = [sys.executable, "-c", f"print('progress'); print({offline!r})"]
    done = _cograsp("record-result", "mine", "--title", "Mine", "--folder", str(tmp_path), "--run", *printer, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    entry = json.loads((tmp_path / "mine.json").read_text())
    assert entry["kind"] == "offline" and entry["result"]["scenarios"] == 7
    assert entry["command"] == shlex.join(printer) and entry["commit"]
    for bad, says in (([sys.executable, "-c", "print('{}')"], "neither"), ([sys.executable, "-c", "import sys; sys.exit(3)"], "exited with 3")):
        done = _cograsp("record-result", "bad", "--title", "Bad", "--folder", str(tmp_path), "--run", *bad, cwd=ROOT)
        assert done.returncode == 2 and says in done.stderr and len(done.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "bad.json").exists()
