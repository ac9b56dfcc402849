"""Benchmark the panda's pushes (corridor, seeded random goals, link obstacle) in MuJoCo.

The figures go to OUT/benchmark.json (``--formulations``: OUT/formulations.json) as
``tasks.arm_pushing.benchmark.main`` writes them, and to a page under docs/benchmarks/
(``--page PATH``, ``--no-page``): arm_pushing.md at the default 10 Hz, arm_pushing_25hz.md
with ``--replan-rate 25`` (one page per rate), arm_pushing_25hz_interior.md with
``--replan-solver interior`` besides (one per re-plan path).
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from tasks.arm_pushing.benchmark import main
from toolkit.cli import count
from toolkit.provenance import machine, markdown_table, write_page

PAGES = Path(__file__).resolve().parents[1] / "docs" / "benchmarks"
PROGRAM = "python scripts/benchmark_arm_pushing.py"


def _f(x, fmt: str, scale: float = 1.0) -> str:
    return "-" if x is None else format(scale * x, fmt)


def _budget(b: float | None) -> str:
    return "none (deterministic)" if b is None else f"{b:g} s"


def _closed(cl: dict | None) -> tuple:
    if not cl:
        return ("-",) * 9
    return (_f(cl.get("final_position_error_m"), ".2f", 100),
            _f(cl.get("final_heading_error_rad"), ".1f", 180 / np.pi), cl.get("arm_collisions"),
            _f(cl.get("min_link_clearance_m"), ".1f", 1e3),
            _f(cl.get("max_joint_limit_violation_rad"), ".1f", 1e3),
            _f(cl.get("max_torque_ratio"), ".2f"), _f(cl.get("replan_time_median_s"), ".0f", 1e3),
            f"{cl.get('fallbacks')} / {cl.get('replans')}", cl.get("deadline_misses"))  # fmt: skip


CLOSED = ("end error [cm]", "heading error [deg]", "arm collisions", "min link clearance [mm]",
          "joint limit overshoot [mrad]", "max torque / limit", "median re-plan [ms]",
          "fallbacks / re-plans", "deadline misses")  # fmt: skip


def sections(res: dict) -> list[tuple[str, str]]:
    """The page of the default run: the corridor, the link obstacle, the random goals."""
    out = []
    cor = res.get("corridor") or {}
    if cor:
        runs = [cor[k] for k in cor if k.startswith("closed_loop")]
        rows = [("closed loop", _budget(r.get("time_budget_s")), *_closed(r)) for r in runs]
        text = (f"Plan {cor.get('status')} in {_f(cor.get('plan_time_s'), '.2f')} s "
                f"({count(cor.get('iterations'), 'iterations')}), audit {cor.get('audit')}.\n\n"
                + markdown_table(("run", "re-plan budget", *CLOSED), rows))  # fmt: skip
        out.append(("Corridor", text))
    lo = res.get("link_obstacle") or {}
    if lo:
        rows = [(k.replace("_", " "), r.get("status"), _f(r.get("plan_time_s"), ".2f"),
                 _f(r.get("planned_min_clearance_m"), ".1f", 1e3), r.get("arm_collisions"),
                 _f(r.get("min_link_clearance_m"), ".1f", 1e3)) for k, r in lo.items()]  # fmt: skip
        head = ("plan", "status", "plan [s]", "planned min clearance [mm]",
                "MuJoCo arm collisions", "MuJoCo min link clearance [mm]")  # fmt: skip
        out.append(("Link obstacle, open loop", markdown_table(head, rows)))
    rnd = res.get("random") or []
    rows = [(r["scenario"], r.get("status"), _f(r.get("plan_time_s"), ".2f"),
             *_closed(r.get("closed_loop"))) for r in rnd]  # fmt: skip
    budget = res.get("random_time_budget_s")
    text = (f"{len(rnd)} random goals, re-plan budget {_budget(budget)}.\n\n"
            + markdown_table(("goal", "status", "plan [s]", *CLOSED), rows))  # fmt: skip
    out.append(("Random goals, closed loop", text))
    t = res.get("targets") or {}
    out.append(("Targets", markdown_table(("target", "value"), t.items())))
    return out


def formulation_sections(res: dict) -> list[tuple[str, str]]:
    """The page of ``--formulations``: Coal's signed distance against polytope (KKT) rows."""
    rows = []
    for name, row in res.items():
        for label in ("signed_distance", "polytope"):
            r = row[label]
            rows.append((name, label, r["status"], _f(r["wall_s"], ".2f"), _f(r["cpu_s"], ".2f"),
                         r["iterations"], _f(r["node_clearance_m"], ".1f", 1e3)))  # fmt: skip
    head = ("scenario", "obstacle rows", "status", "wall [s]", "CPU [s]", "iterations",
            "node clearance [mm]")  # fmt: skip
    return [("Obstacle rows of the arm: signed distance against polytope (KKT)",
             "Build and solve, from the same straight-line guess.\n\n"
             + markdown_table(head, rows))]  # fmt: skip


def run(argv: list[str] | None = None) -> int:
    """Run the task's benchmark, then write the page of what it wrote; its exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    pages = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    pages.add_argument("--page", type=Path, default=None)
    pages.add_argument("--no-page", action="store_true")
    mine, task_args = pages.parse_known_args(argv)
    peek = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    peek.add_argument("--out", type=Path, default=Path("out/arm_pushing"))
    peek.add_argument("--formulations", action="store_true")
    peek.add_argument("--replan-rate", type=float, default=10.0)
    peek.add_argument("--replan-solver", default="ipopt")
    known, _ = peek.parse_known_args(task_args)
    if "-h" in task_args or "--help" in task_args:
        print("page options: --page PATH (the Markdown page of the figures), --no-page")
    started = machine()
    status = main(task_args)
    if mine.no_page:
        return status
    name = "formulations.json" if known.formulations else "benchmark.json"
    res = json.loads((known.out / name).read_text(encoding="utf-8"))
    if known.formulations:
        page = mine.page or PAGES / "arm_pushing_formulations.md"
        title, secs = "Arm pushing: obstacle formulations", formulation_sections(res)
    else:
        rate = "" if known.replan_rate == 10.0 else f"_{known.replan_rate:g}hz"
        path = "" if known.replan_solver == "ipopt" else f"_{known.replan_solver}"
        page = mine.page or PAGES / f"arm_pushing{rate}{path}.md"  # per rate and re-plan path
        title, secs = "Arm pushing: corridor, link obstacle, random goals", sections(res)
    write_page(page, title, argv, secs, program=PROGRAM, started=started)
    return status


if __name__ == "__main__":
    sys.exit(run())
