"""Reach task benchmark: solve time per obstacle formulation (median of 3), iterations, replay."""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tasks.reach import problem as reach  # noqa: E402

REPEATS = 3


def run() -> dict:
    """Median Ipopt solve time [s] of each formulation over 3 solves (build excluded)."""
    setup = reach.build("two_boxes")
    out = {"scenario": "two_boxes", "N": setup.scenario.N, "target_s": 2.0}
    for f in reach.FORMULATIONS:
        runs = [reach.solve(setup, f) for _ in range(REPEATS)]
        times = [t for _, t in runs]
        p = runs[-1][0]
        _, sim = reach.replay(setup, p)
        out[f] = {
            "status": p.status,
            "solve_time_s": statistics.median(times),
            "solve_times_s": times,
            "build_time_s": p.stats["build_time_s"],
            "iterations": p.stats["iterations"],
            "homotopy_steps": p.stats["homotopy_steps"],
            "objective": p.stats["objective"],
            "max_complementarity_residual": p.stats["max_complementarity_residual"],
            "sim_final_position_error_m": sim["final_position_error_m"],
            "sim_max_penetration_m": sim["max_penetration_m"],
        }
    return out


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
