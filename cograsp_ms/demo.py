"""`cograsp demo`: the lab scenario end to end.

Candidates, feasibility of every pair, the first feasible pair in the oracle's ranking
(the CE model replaces this choice once a trained model is bundled), its TOPP-RA-timed
trajectory executed in full physics and filmed off-screen. Writes the mp4 and
summary.json into the output folder.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cograsp_ms.execution import execute_pair
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.scenario import Scenario
from cograsp_ms.writing import write_json_atomic

DEMO_SCENARIO = dict(scene="lab", obj="lab_bar", table=0, yaw_index=0)


def run_demo(out: str | Path) -> dict:
    scenario = Scenario.load(**DEMO_SCENARIO)
    oracle = FeasibilityOracle(scenario)
    labels = oracle.label_all()
    feasible = np.argwhere(labels.S)
    if len(feasible) == 0:
        raise RuntimeError("demo scenario has no feasible pair")
    i, j = (int(v) for v in feasible[0])
    result, video = execute_pair(scenario, i, j, video_dir=out, oracle=oracle)
    summary = {
        "scenario": f"{scenario.scene.name}/{scenario.obj.name}/table {scenario.table}",
        "pair": [i, j],
        "feasible_pairs": int(labels.S.sum()),
        "candidates": len(oracle.candidates),
        **result.to_json(),
        "video": video,
    }
    write_json_atomic(Path(out) / "summary.json", summary)
    return summary
