"""Seconds to find the grasp candidates of an object with many handles, against their number.

A 2 x 1.2 m panel in the lab scene whose edge carries rows of thin handles (a ring of them
within 3 cm of the outline, the handle limit), spaced closer and closer; one
`grasp_candidates` call per spacing. Every handle's base samples go through the filters;
packed this densely the handles block each other's approach corridors, so few or no
candidates survive. Candidate generation was quadratic in the handles (1000
took 81 s); it should now be linear, so "cpu_seconds_per_handle" should stay about constant
down the rows. Prints one JSON object: per count, the handles, the candidates found, wall
and CPU seconds, and the ratio of the largest count's CPU seconds per handle to the smallest's.
Run: .venv/bin/python benchmarks/candidate_speed.py [--steps 0.05 0.025 0.0125]
"""

import argparse
import json
import tempfile
import time
from pathlib import Path

from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.provenance import provenance
from cograsp_ms.scenario import Scenario

HALF_X, HALF_Y, RING = 1.0, 0.6, 0.03


def edge_handles(step: float) -> list[tuple[float, float]]:
    """Grid points `step` apart that lie within RING of the panel's outline."""
    nx, ny = int(2 * HALF_X / step) + 1, int(2 * HALF_Y / step) + 1
    grid = [(round(-HALF_X + step * i, 4), round(-HALF_Y + step * j, 4)) for i in range(nx) for j in range(ny)]
    return [p for p in grid if min(HALF_X - abs(p[0]), HALF_Y - abs(p[1])) < RING]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=float, nargs="+", default=[0.05, 0.025, 0.0125], help="handle spacing (m), one run each")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for step in args.steps:
            handles = edge_handles(step)
            spec = {
                "polygon": [[-HALF_X, -HALF_Y], [HALF_X, -HALF_Y], [HALF_X, HALF_Y], [-HALF_X, HALF_Y]],
                "thickness": 0.02,
                "mass": 0.9,
                "handles": [{"position": p, "radius": 0.002, "height": 0.1} for p in handles],
            }
            path = Path(folder) / f"ring_{step}.json"
            path.write_text(json.dumps(spec))
            scenario = Scenario.load("lab", str(path), 0, 0)
            start, cpu = time.perf_counter(), time.process_time()
            found = grasp_candidates(scenario)
            seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
            rows.append(
                {
                    "step": step,
                    "handles": len(handles),
                    "candidates": len(found),
                    "seconds": seconds,
                    "cpu_seconds": cpu,
                    "cpu_seconds_per_handle": cpu / len(handles),
                }
            )
    ratio = rows[-1]["cpu_seconds_per_handle"] / rows[0]["cpu_seconds_per_handle"]
    print(json.dumps({"runs": rows, "per_handle_ratio_largest_to_smallest": ratio, "provenance": provenance()}))


if __name__ == "__main__":
    main()
