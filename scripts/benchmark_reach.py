"""Reach task benchmark: solve time per obstacle formulation (median of 3), iterations, replay."""

from __future__ import annotations

import dataclasses
import json
import statistics

from tasks.reach import FORMULATIONS, SCENARIOS, load_model, plan
from tasks.reach.validate import replay

REPEATS = 3


def run() -> dict:
    """Median Ipopt solve time [s] of each formulation over 3 solves (build excluded)."""
    base = SCENARIOS["two_boxes"]
    model = load_model(base)
    out = {"scenario": "two_boxes", "N": base.N, "target_s": 2.0}
    for f in FORMULATIONS:
        sc = dataclasses.replace(base, formulation=f)
        runs = [plan(sc, model) for _ in range(REPEATS)]
        times = [p.stats["total_solve_time_s"] for p in runs]
        p = runs[-1]
        _, sim = replay(p, sc, model)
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
