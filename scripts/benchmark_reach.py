"""Reach task benchmark: solve time per obstacle formulation (median of 3), iterations, replay."""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
from pathlib import Path

from tasks.reach import FORMULATIONS, SCENARIOS, load_model, plan
from tasks.reach.validate import replay
from toolkit.provenance import machine, markdown_table, write_page

REPEATS = 3
PAGE = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "reach.md"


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


def page_sections(res: dict) -> list[tuple[str, str]]:
    """The page: one row per obstacle formulation (solve, build, iterations, MuJoCo replay)."""
    rows = []
    for f in FORMULATIONS:
        r = res[f]
        rows.append((f, r["status"], f"{r['solve_time_s']:.2f}",
                     " / ".join(f"{t:.2f}" for t in r["solve_times_s"]), f"{r['build_time_s']:.2f}",
                     r["iterations"], r["homotopy_steps"], f"{r['objective']:.5g}",
                     f"{r['max_complementarity_residual']:.1e}",
                     f"{100 * r['sim_final_position_error_m']:.2f}",
                     f"{1e3 * r['sim_max_penetration_m']:.2f}"))  # fmt: skip
    head = ("formulation", "status", "median solve [s]", "solves [s]", "build [s]",
            "iterations", "homotopy steps", "cost", "complementarity residual",
            "replay end error [cm]", "replay max penetration [mm]")  # fmt: skip
    text = (
        f"Scenario `{res['scenario']}` (N = {res['N']}), each formulation planned "
        f"{REPEATS} times with `tasks.reach.plan` (the polytope formulation starts from the "
        "signed-distance plan: its solve time includes that plan's), then replayed with joint "
        "torques in MuJoCo (`tasks.reach.validate.replay`).\n\n" + markdown_table(head, rows)
    )
    return [("Obstacle formulations", text)]


def main(argv=None) -> int:
    """Run the benchmark, print its JSON and write its page; 0 when done."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    args = ap.parse_args(argv)
    started = machine()
    res = run()
    print(json.dumps(res, indent=2))
    if not args.no_page:
        title = "Reach: signed-distance and polytope obstacles"
        write_page(args.page, title, argv, page_sections(res),
                   program="python scripts/benchmark_reach.py", started=started)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
