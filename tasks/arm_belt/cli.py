"""Two arms route the belt for a layout, run it in MuJoCo, write plan, report, playback, plots."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from tasks.arm_belt.model import load_model
from tasks.arm_belt.outputs import plot_plan, write_playback
from tasks.arm_belt.scenarios import SCENARIOS, Scenario, scenario
from tasks.arm_belt.solve import plan as make_plan
from tasks.arm_belt.validate import execute
from tasks.belt_drive import SCENARIOS as BELT_SCENARIOS
from toolkit.errors import InfeasibleError, ProblemError, ToolkitError
from toolkit.fileio import write_json
from toolkit.plan import Plan

#: Frame period of the recorded run for playback [s].
RECORD_DT = 1 / 30


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    """The runner's command line (the layout options of plan_belt_drive)."""
    ap = argparse.ArgumentParser(description=__doc__)
    named = "a named scenario (default nominal; not with the numbers below)"
    ap.add_argument("--layout", default=None, choices=sorted(SCENARIOS), help=named)
    for key, what in (("x2", "retracted x of pulley 2"), ("y2", "y of pulley 2"),
                      ("r1", "radius of pulley 1"), ("r2", "radius of pulley 2")):  # fmt: skip
        ap.add_argument(f"--{key}", type=float, default=None, help=f"{what} [m] (default nominal)")
    length = "belt rest length [m] (default: taut with the tensioner at mid-travel)"
    ap.add_argument("--belt-length", type=float, default=None, help=length)
    ap.add_argument("--out", default=None, help="output folder (default out/arm_belt/LAYOUT)")
    ap.add_argument("--no-html", dest="html", action="store_false", help="skip playback.html")
    return ap.parse_args(argv)


def scenario_from(args: argparse.Namespace) -> Scenario:
    """The named scenario, or one for the layout numbers given (the rest the nominal's).

    Raises:
        ProblemError: Both a name and numbers, or numbers the belt cannot span.
    """
    nums = {k: getattr(args, k) for k in ("x2", "y2", "r1", "r2", "belt_length")}
    if all(v is None for v in nums.values()):
        return SCENARIOS[args.layout or "nominal"]
    if args.layout is not None:
        raise ProblemError("give either --layout or the layout's numbers, not both")
    nominal = BELT_SCENARIOS["nominal"]
    length = nums.pop("belt_length")
    geo = {k: (getattr(nominal, k) if v is None else v) for k, v in nums.items()}
    return scenario(**geo, belt_length=length)


def plan_report(plan: Plan) -> dict:
    """Status, timings and iterations of both stages, the formulation used."""
    st, routing = plan.stats, plan.meta.get("routing", {})
    return {
        "status": plan.status if plan.meta.get("stage") == "tracking" else "routing_failed",
        "formulation": plan.meta.get("formulation", "two-stage"),
        "solve_time_s": (routing.get("solve_time_s") or 0.0) + (st.get("solve_time_s") or 0.0),
        "plan_cpu_s": st.get("plan_cpu_s"),
        "max_complementarity_residual": routing.get("max_complementarity_residual"),
        "routing": routing,
        "tracking": {
            k: st.get(k)
            for k in (
                "iterations",
                "solve_time_s",
                "build_time_s",
                "tracking_cpu_s",
                "max_dynamics_defect",
                "max_constraint_violation",
                "rounds",
            )
        },  # fmt: skip
    }


def run(args: argparse.Namespace) -> int:
    """Plan, execute and write the outputs of one layout; the exit code."""
    scen = scenario_from(args)
    out = Path(args.out or f"out/arm_belt/{scen.name}")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    report: dict = {"task": "arm_belt", "scenario": scen.name, "layout": scen.to_dict()}
    model = load_model(scen)
    plan = make_plan(scen, model)
    plan.save(out / "plan.npz")
    report.update(plan_report(plan))
    solved = report["status"] == "solved"
    recording = None
    if plan.meta.get("stage") == "tracking":
        run_report, recording = execute(plan, scen, model, record_dt=RECORD_DT)
        report.update(run_report)
        plot_plan(out / "plots.png", model, plan, f"arm_belt {scen.name}: plan {plan.status}")
        report["plots"] = str(out / "plots.png")
    if args.html and recording is not None:
        write_playback(out / "playback.html", model, plan, recording)
        report["playback"] = str(out / "playback.html")
    report["wall_time_s"] = time.time() - t0
    write_json(out / "report.json", report)
    sim, arms = report.get("sim") or {}, report.get("arms") or {}
    print(
        f"{scen.name}: plan {report['status']} ({report['formulation']}, "
        f"{report['plan_cpu_s'] or 0:.1f} s CPU); MuJoCo: routed={report.get('routed')} "
        f"wrap={[round(w, 1) for w in sim.get('wrap_angle_deg', [])]} "
        f"ratio={sim.get('transmission_ratio')}; arm collisions {arms.get('arm_collisions')}, "
        f"arm-arm clearance {1e3 * (arms.get('min_arm_arm_clearance_m') or 0):.1f} mm, "
        f"torque ratio {arms.get('max_torque_ratio')}, tracking "
        f"{1e3 * (arms.get('max_grasp_tracking_error_m') or 0):.1f} mm -> {out}"
    )
    return 0 if solved and report.get("routed") else 1


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``plan_arm_belt_drive [--layout NAME | --x2 --y2 --r1 --r2 --belt-length]``.

    Returns the exit code: 0 the plan was solved and routed the belt in MuJoCo with the arms
    within their limits and clear of each other and the drive; 1 a valid request not met; 2
    bad input or a layout out of the belt's or the arms' reach (one line ``error: ...``).
    """
    args = parse(argv)
    try:
        return run(args)
    except InfeasibleError as err:
        print(f"error: infeasible: {err}", file=sys.stderr)
        return 2
    except ToolkitError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
