"""Command line of the reach: plan around the boxes, audit, replay in MuJoCo, write outputs."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

from tasks.reach.model import load_model
from tasks.reach.outputs import make_report, write_outputs
from tasks.reach.scenarios import FORMULATIONS, SCENARIOS
from tasks.reach.solve import plan
from tasks.reach.validate import evaluate
from toolkit.errors import ToolkitError

DESCRIPTION = (
    "Plan the 3-link arm reach around two boxes, replay it in MuJoCo, write report/plan/HTML/plots."
)


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    """Arguments: --formulation, --scenario, --out (default ./out/reach)."""
    ap = argparse.ArgumentParser(description=DESCRIPTION)
    ap.add_argument("--formulation", choices=FORMULATIONS, default="signed_distance")
    ap.add_argument("--scenario", choices=list(SCENARIOS), default="two_boxes")
    ap.add_argument("--out", type=Path, default=Path.cwd() / "out" / "reach")
    return ap.parse_args(argv)


def _progress(e: dict) -> None:
    res = e.get("residual", 0.0)
    print(f"  homotopy step {e['step']}: delta {e['delta']:.1e} {e['status']} "
          f"({e['iterations']} it, {e['time_s']:.2f} s, residual {res:.1e})")  # fmt: skip


def plan_and_check(formulation: str, scenario: str = "two_boxes", progress=None) -> dict:
    """Solve, audit and replay; return the pieces (scenario, model, plan, rollout, report)."""
    sc = dataclasses.replace(SCENARIOS[scenario], formulation=formulation)
    model = load_model(sc)
    p = plan(sc, model, progress)
    checks, rollout = evaluate(p, sc, model)
    report = make_report(sc, model, p, checks)
    return {"scenario": sc, "model": model, "plan": p, "rollout": rollout, "report": report}


def _print_summary(r: dict) -> None:
    sim = r.get("sim", {})
    print(
        f"reach/{r['scenario']} ({r['formulation']}): {r['status']} in {r['solve_time_s']:.2f} s, "
        f"{r['iterations']} iterations, {r['homotopy_steps']} homotopy steps"
    )
    print(
        f"  dynamics defect {r['max_dynamics_defect']:.1e}, complementarity "
        f"{r['max_complementarity_residual']:.1e}, "
        f"audit min clearance {r['min_clearance_m'] * 1e3:.2f} mm"
    )
    if sim:
        print(
            f"  MuJoCo: final ee error {sim['final_position_error_m'] * 1e3:.2f} mm, RMS "
            f"{sim['rms_position_error_m'] * 1e3:.2f} mm, "
            f"penetration {sim['max_penetration_m'] * 1e3:.2f} mm, "
            f"min distance {sim['min_distance_m'] * 1e3:.2f} mm, contacts {sim['contact_steps']}"
        )


def main(argv: list[str] | None = None) -> int:
    """Run the reach; exit 0 when solved, 1 when not, 2 on bad input (one ``error:`` line)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    args = parse(argv)
    t0 = time.perf_counter()
    try:
        args.out.mkdir(parents=True, exist_ok=True)  # fail before solving, not after
        res = plan_and_check(args.formulation, args.scenario, _progress)
        write_outputs(args.out, res["scenario"], res["model"], res["plan"], res["report"],
                      res["rollout"])  # fmt: skip
    except (ToolkitError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    r = res["report"]
    _print_summary(r)
    print(
        f"  wrote {args.out}/{{plan.npz, report.json, playback.html, plots.png}} "
        f"({time.perf_counter() - t0:.1f} s total)"
    )
    return 0 if r["status"] == "solved" else 1
