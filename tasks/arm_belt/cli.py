"""Two arms route the belt for a layout, run it in MuJoCo, write plan, report, playback, plots."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from tasks.arm_belt.model import load_model
from tasks.arm_belt.outputs import plot_plan, write_playback
from tasks.arm_belt.scenarios import SCENARIOS, Scenario, scenario
from tasks.arm_belt.solve import plan as make_plan
from tasks.arm_belt.validate import MAX_LIMIT_RAD, MAX_TRACKING_M, execute
from tasks.belt_drive import SCENARIOS as BELT_SCENARIOS
from toolkit.cli import (
    ArgParser,
    Elapsed,
    RequestError,
    add_common_flags,
    check_out,
    files_line,
    metres,
    print_result,
    run_main,
    seconds,
)
from toolkit.fileio import write_json
from toolkit.plan import Plan

#: Frame period of the recorded run for playback [s].
RECORD_DT = 1 / 30


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    """The runner's command line (the layout options of plan_belt_drive)."""
    ap = ArgParser(description=__doc__)
    named = "a named scenario (default nominal; not with the numbers below)"
    ap.add_argument("--layout", default=None, choices=sorted(SCENARIOS), help=named)
    for key, what in (("x2", "retracted x of pulley 2"), ("y2", "y of pulley 2"),
                      ("r1", "radius of pulley 1"), ("r2", "radius of pulley 2")):  # fmt: skip
        ap.add_argument(f"--{key}", type=float, default=None, help=f"{what} [m] (default nominal)")
    length = "belt rest length [m] (default: taut with the tensioner at mid-travel)"
    ap.add_argument("--belt-length", type=float, default=None, help=length)
    add_common_flags(ap, "out/arm_belt/LAYOUT")
    return ap.parse_args(argv)


def scenario_from(args: argparse.Namespace) -> Scenario:
    """The named scenario, or one for the layout numbers given (the rest the nominal's).

    Raises:
        RequestError: Both a name and numbers.
        ProblemError: Numbers the belt cannot span.
    """
    nums = {k: getattr(args, k) for k in ("x2", "y2", "r1", "r2", "belt_length")}
    if all(v is None for v in nums.values()):
        return SCENARIOS[args.layout or "nominal"]
    if args.layout is not None:
        raise RequestError("give either --layout or the layout's numbers, not both", "--layout")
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


def verdict(report: dict) -> tuple[int, str]:
    """0 and why when the belt was routed with the arms within their limits, else 1 and why."""
    if report["status"] != "solved":
        return 1, f"plan {report['status']}"
    sim, arms = report.get("sim") or {}, report.get("arms") or {}
    misses = []
    if not sim.get("success"):
        wrap = ", ".join(f"{w:.0f}" for w in sim.get("wrap_angle_deg", []))
        misses.append(f"the belt not routed in MuJoCo (wrap {wrap} deg)")
    if arms.get("arm_collisions"):
        misses.append(f"{arms['arm_collisions']} steps with an arm collision")
    if not arms.get("clearance_kept", True):
        misses.append("a planned clearance not kept")
    if (arms.get("max_joint_limit_violation_rad") or 0.0) > MAX_LIMIT_RAD:
        misses.append(
            f"a joint limit overrun by {1e3 * arms['max_joint_limit_violation_rad']:.1f} mrad"
        )
    if (arms.get("max_torque_ratio") or 0.0) > 1.0:
        misses.append(f"torque {arms['max_torque_ratio']:.2f} x its limit")
    if (arms.get("max_grasp_tracking_error_m") or 0.0) > MAX_TRACKING_M:
        misses.append(f"grasp tracking {metres(arms['max_grasp_tracking_error_m'])}")
    if misses:
        return 1, "; ".join(misses)
    return 0, "solved, the belt routed in MuJoCo, the arms within their limits and clear"


def run(args: argparse.Namespace) -> int:
    """Plan, execute and write the outputs of one layout; the exit code."""
    started = time.perf_counter()
    scen = scenario_from(args)
    out = Path(args.out or f"out/arm_belt/{scen.name}")
    check_out(out)
    report: dict = {"task": "arm_belt", "scenario": scen.name, "layout": scen.to_dict()}
    model = load_model(scen)
    print(f"planning {scen.name}: the belt's hand paths, then both arms in joint space ...",
          flush=True)  # fmt: skip
    with Elapsed("planning"):
        plan = make_plan(scen, model)
    plan.save(out / "plan.npz")
    files = ["plan.npz", "report.json"]
    report.update(plan_report(plan))
    recording = None
    if plan.meta.get("stage") == "tracking":
        print("running both arms under computed torque in MuJoCo, then the drive ...", flush=True)
        with Elapsed("MuJoCo"):
            run_report, recording = execute(plan, scen, model, record_dt=RECORD_DT)
        report.update(run_report)
        plot_plan(out / "plots.png", model, plan, f"arm_belt {scen.name}: plan {plan.status}")
        report["plots"] = str(out / "plots.png")
        files.append("plots.png")
    if not args.no_html and recording is not None:
        write_playback(out / "playback.html", model, plan, recording)
        report["playback"] = str(out / "playback.html")
        files.append("playback.html")
    report["wall_time_s"] = time.perf_counter() - started
    write_json(out / "report.json", report)
    sim, arms = report.get("sim") or {}, report.get("arms") or {}
    ratio = sim.get("transmission_ratio")
    print(f"{scen.name}: plan {report['status']} ({report['formulation']}, "
          f"{seconds(report['plan_cpu_s'] or 0)} CPU)")  # fmt: skip
    if sim:
        wrap = ", ".join(f"{w:.0f}" for w in sim.get("wrap_angle_deg", []))
        print(f"MuJoCo: routed {report.get('routed')}, wrap angles [{wrap}] deg, transmission "
              f"ratio {'n/a' if ratio is None else f'{ratio:.3f}'} (expected "
              f"{sim.get('expected_ratio', float('nan')):.3f})")  # fmt: skip
        print(f"arms: collisions {arms.get('arm_collisions')}, arm-arm clearance "
              f"{metres(arms.get('min_arm_arm_clearance_m'))}, torque / limit "
              f"{arms.get('max_torque_ratio', float('nan')):.2f}, grasp tracking "
              f"{metres(arms.get('max_grasp_tracking_error_m'))}")  # fmt: skip
    print(files_line(out, files, started))
    return print_result(*verdict(report))


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``plan_arm_belt_drive [--layout NAME | --x2 --y2 --r1 --r2 --belt-length]``.

    Returns the exit code: 0 the plan was solved and routed the belt in MuJoCo with the arms
    within their limits and clear of each other and the drive; 1 a valid request not met; 2
    bad input or a layout out of the belt's or the arms' reach (one line ``error: ...``;
    --debug: the traceback).
    """
    return run_main(lambda a: run(parse(a)), argv)
