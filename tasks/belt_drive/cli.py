"""Plan the belt routing for a layout, replay it in MuJoCo, write plan, report, playback, plots.

Usage: python scripts/plan_belt_drive.py [--layout nominal | --x2 X --y2 Y --r1 R --r2 R]
Writes DIR/{plan.npz, report.json, playback.html, plots.png} (DIR = out/belt_drive/<layout>
or --out). Exit codes: 0 the plan was solved, audited and routed the belt in MuJoCo; 1 a
valid request not met (the last line, ``result: ...``, says why); 2 bad input, a layout the
belt cannot span or one out of its reach (one ``error: ...`` line on stderr; --debug shows
the traceback).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from tasks.belt_drive.geometry import audit_hands
from tasks.belt_drive.keypoints import hand_path, keypoint_path
from tasks.belt_drive.model import BeltModel, load_model
from tasks.belt_drive.outputs import plan_forces, plot_belt_plan, write_belt_playback
from tasks.belt_drive.problem import GUESSES, SEAT
from tasks.belt_drive.routing import spread_routing_path
from tasks.belt_drive.scenarios import NOMINAL, SCENARIOS, Scenario, belt_span, layout
from tasks.belt_drive.seat import seat_forces
from tasks.belt_drive.solve import plan as make_plan
from tasks.belt_drive.tuning import MAX_ITER, TOL
from tasks.belt_drive.validate import keypoint_agreement, plan_belt, replay_path, sim_entry
from toolkit.cli import (
    ArgParser,
    Elapsed,
    add_common_flags,
    check_out,
    count,
    files_line,
    homotopy_printer,
    metres,
    print_result,
    run_main,
    seconds,
)
from toolkit.errors import InfeasibleError, ProblemError
from toolkit.fileio import write_json
from toolkit.plan import Plan

#: What each phase of the plan does (the seed's subtasks).
SUBTASKS = {
    "over": "subtask 1: hook the belt off pulley 1's side and carry it over pulley 2",
    "wrap": "subtask 2: lower it beyond pulley 2 and pull it round pulley 2's far side",
    "seat": "after the release: the tensioner pushes pulley 2 out until the belt is seated",
}
#: Frame period of the recorded replay for playback [s].
RECORD_DT = 1 / 30


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    """The runner's command line."""
    ap = ArgParser(description=__doc__.splitlines()[0])
    named = "a named layout (default nominal; not with the numbers below)"
    ap.add_argument("--layout", default=None, choices=sorted(SCENARIOS), help=named)
    for key, what in (
        ("x2", "retracted x of pulley 2"),
        ("y2", "y of pulley 2"),
        ("r1", "radius of pulley 1"),
        ("r2", "radius of pulley 2"),
    ):
        ap.add_argument(f"--{key}", type=float, default=None, help=f"{what} [m] (default nominal)")
    length = "belt rest length [m] (default: taut with the tensioner at mid-travel)"
    ap.add_argument("--belt-length", type=float, default=None, help=length)
    guess = "initial guess: from the layout's geometry, or traced in MuJoCo"
    ap.add_argument("--guess", default="geometry", choices=sorted(GUESSES), help=guess)
    ap.add_argument("--max-iter", type=int, default=MAX_ITER, help="Ipopt iterations per δ step")
    ap.add_argument(
        "--fallback-scripted",
        action="store_true",
        help="if the plan does not solve, replay the hand-scripted routing (labelled as such)",
    )
    ap.add_argument("--png", action="store_true", help="also render playback.html to PNG")
    seat = "skip phase 'seat' (the hands let go, the tensioner seats the belt in the plan)"
    ap.add_argument("--no-seat", dest="seat", action="store_false", help=seat)
    add_common_flags(ap, "out/belt_drive/<layout>")
    return ap.parse_args(argv)


def scenario_from(args: argparse.Namespace) -> Scenario:
    """The named layout, or one generated from the numbers given (the rest the nominal's).

    Raises:
        ProblemError: Both a name and numbers, or numbers the belt cannot span.
    """
    nums = {k: getattr(args, k) for k in ("x2", "y2", "r1", "r2", "belt_length")}
    if all(v is None for v in nums.values()):
        return SCENARIOS[args.layout or "nominal"]
    if args.layout is not None:
        raise ProblemError("give either --layout or the layout's numbers, not both")
    length = nums.pop("belt_length")
    geo = {k: (getattr(NOMINAL, k) if v is None else v) for k, v in nums.items()}
    return layout(**geo, belt_length=length)


def layout_numbers(scen: Scenario, model: BeltModel) -> dict:
    """The layout's numbers for the report: distances, radii, belt and its span [m]."""
    lo, hi = belt_span(scen)
    return {
        "center_distance_m": scen.center_distance,
        "direction_deg": float(np.degrees(np.arctan2(scen.y2, scen.x2))),
        "r1_m": scen.r1,
        "r2_m": scen.r2,
        "belt_length_m": scen.belt_length,
        "identified_belt_length_m": model.keypoints.belt_length,
        "belt_span_m": [lo, hi],
        "belt_length_mid_travel_m": scen.open_length(0.5 * scen.tensioner_travel),
        "n_vertices": scen.n_vertices,
    }


def contact_report(plan: Plan, model: BeltModel) -> dict:
    """Planned pulley contact forces at the end of the plan [N] against the seated belt's.

    See :func:`tasks.belt_drive.seat.seat_forces`; without phase "seat" the plan ends at the
    release, the hands holding the belt, and the expected forces are not defined (0).
    """
    plan_belt(plan, model)
    out = seat_forces(plan, model)
    out["planned_contact_force_source"] = "the release (no phase seat: the hands hold the belt)"
    if SEAT in plan.phases:
        st = plan.stats.get(SEAT, {})
        out["planned_contact_force_source"] = "the end of phase seat" + (
            "" if plan.success else f" (not solved: {plan.status}; its last accepted δ step)"
        )
        out["seat"] = {
            "status": plan.status,
            "what": "hands released, tensioner force ramped to the scenario's, belt seated",
        } | {k: st.get(k) for k in ("iterations", "solve_time_s", "homotopy_steps",
                                    "max_complementarity_residual")}  # fmt: skip
    return out


def _plan_report(plan: Plan, model: BeltModel, audit, accepted: bool) -> dict:
    """Status, acceptance, solver figures, the clearance audit and the keypoint model of a plan."""
    st = plan.stats
    rst = st.get("routing") or st  # the routing's figures; phase "seat" has its own block
    return dict(
        status=st.get("routing", {}).get("status", plan.status),
        accepted=bool(accepted),
        solve_time_s=st.get("solve_time_s"),
        build_time_s=st.get("build_time_s"),
        iterations=st.get("iterations"),
        homotopy_steps=st.get("homotopy_steps"),
        grid_dt_s=st.get("dt_s"),
        routing_attempts=st.get("attempts"),
        final_delta=st.get("final_delta"),
        objective=st.get("objective"),
        max_dynamics_defect=rst.get("max_dynamics_defect"),
        max_complementarity_residual=rst.get("max_complementarity_residual"),
        max_constraint_violation=rst.get("max_constraint_violation"),
        min_clearance_m=audit.min_distance,
        clearance=audit.to_dict() | {"what": "hand spheres vs pulley cores and flanges (Coal)"},
        keypoint_params=model.keypoints.to_dict(),
        keypoint_vertices=plan.meta["keypoint_vertices"],
        guess=plan.meta.get("guess"),
        phases=[
            {"name": ph, "subtask": SUBTASKS.get(ph, ""), "duration_s": float(plan.durations[ph])}
            for ph in plan.phases
        ],
    ) | contact_report(plan, model)


def _replay(args, out: Path, model: BeltModel, plan: Plan, accepted: bool, report: dict):
    """Replay the plan (or, if asked, the scripted routing), write the playback; the source."""
    belt = plan_belt(plan, model)
    times, hands = hand_path(plan)
    keys = keypoint_path(belt, plan)[: len(times)]  # up to the release
    if accepted:
        source, r_times, r_hands = "plan", times, hands
    elif args.fallback_scripted:
        source = "scripted (the plan was not accepted)"
        r_times, r_hands, _, _ = spread_routing_path(model, k=belt.grasp_vertices[0])
        r_times, r_hands = r_times[:-1], r_hands[:-1]  # the scripted hold is re-added
    else:
        report["sim"] = None
        return None
    print(f"replaying the {source} routing in MuJoCo ...", flush=True)
    with Elapsed("MuJoCo replay"):
        rep, rel = replay_path(model, r_times, r_hands, belt.grasp_vertices,
                               record_dt=RECORD_DT)  # fmt: skip
    report["sim"] = sim_entry(rep, source, rel)
    if accepted:
        report["model_vs_sim"] = keypoint_agreement(belt, times, keys, rep.recording)
    label = "plan" if accepted else "scripted"
    if args.no_html:
        return source
    write_belt_playback(
        out / "playback.html", model, belt.grasp_vertices, rep.recording,
        r_times, keys if accepted else None, r_hands, label,
    )  # fmt: skip
    report["playback"] = str(out / "playback.html")
    if args.png:
        from toolkit.viz import render_html_to_png

        render_html_to_png(out / "playback.html", out / "playback.png", budget_ms=3500)
    return source


def _files(out: Path, report: dict) -> list[str]:
    """The files a run wrote (plan, report, plots; the playback and its PNG if written)."""
    files = ["plan.npz", "report.json"]
    if report.get("playback"):
        files.append("playback.html")
        if (out / "playback.png").is_file():
            files.append("playback.png")
    return [*files, "plots.png"]


def _summary(scen: Scenario, report: dict, rst: dict, audit, source) -> None:
    """The console lines of a run: plan, MuJoCo replay, the seated belt's contact forces."""
    its = count(report["iterations"], "iterations")
    seat = (report.get("seat") or {}).get("iterations")
    if seat is not None and report["iterations"] is not None:  # the homotopy lines: routing
        its += f": routing {report['iterations'] - seat}, seat {seat}"
    print(
        f"{scen.name}: plan {report['status']} in {seconds(report['solve_time_s'])} "
        f"({its}; residual "
        f"{rst['max_complementarity_residual']:.1e}, defect {rst['max_dynamics_defect']:.1e}, "
        f"clearance {metres(audit.min_distance)})"
    )
    sim = report.get("sim") or {}
    if sim:
        wrap = ", ".join(f"{w:.0f}" for w in sim.get("wrap_angle_deg", []))
        ratio = sim.get("transmission_ratio")
        ratio = "n/a" if ratio is None else f"{ratio:.3f}"
        expected = sim.get("expected_ratio")
        expected = "" if expected is None else f" (expected {expected:.3f})"
        print(f"MuJoCo replay ({source}): success {sim.get('success')}, wrap angles [{wrap}] "
              f"deg, transmission ratio {ratio}{expected}")  # fmt: skip
    else:
        print("MuJoCo replay: not run (the plan was not accepted)")
    forces = ", ".join(f"{f:.2f}" for f in report["planned_contact_force_n"])
    expected = ", ".join(f"{f:.2f}" for f in report.get("expected_contact_force_n", []))
    print(f"seat {report.get('seat', {}).get('status', 'not planned')}: planned pulley contact "
          f"forces [{forces}] N (expected [{expected}] N), at "
          f"{report['planned_contact_force_source']}")  # fmt: skip


def _verdict(report: dict, accepted: bool) -> tuple[int, str]:
    """0 and why when the plan was accepted and routed the belt in MuJoCo, else 1 and why."""
    sim = report.get("sim") or {}
    if not accepted:
        return 1, (
            f"plan {report['status']}, not accepted (needs solved, residual and defect <= "
            f"{TOL:g}, hand clearance > 0)"
        )
    if not sim.get("success"):
        return 1, "the MuJoCo replay did not seat the belt on both pulleys"
    return 0, "solved, audit passed, the belt routed in MuJoCo"


def run(args: argparse.Namespace) -> int:
    """Plan, audit, replay and write the outputs of one layout; the exit code."""
    scen = scenario_from(args)
    out = Path(args.out or f"out/belt_drive/{scen.name}")
    check_out(out)
    t0 = time.perf_counter()
    report: dict = {"task": "belt_drive", "scenario": scen.name, "layout": scen.to_dict()}
    try:
        model = load_model(scen)
        report["layout_numbers"] = layout_numbers(scen, model)
        print(f"planning the belt routing of {scen.name} (Ipopt, homotopy) ...", flush=True)
        plan = make_plan(scen, model, max_iter=args.max_iter, guess=args.guess,
                         seat=args.seat, progress=homotopy_printer())  # fmt: skip
    except InfeasibleError as err:
        report.update(status="infeasible", message=str(err), solve_time_s=0.0, sim=None)
        report["wall_time_s"] = time.perf_counter() - t0
        write_json(out / "report.json", report)
        print(f"error: {scen.name}: infeasible: {err}", file=sys.stderr)
        return 2
    plan.save(out / "plan.npz")
    st = plan.stats
    times, hands = hand_path(plan)
    audit = audit_hands(model, times, hands, factor=10)
    # the routing is what is accepted and replayed; phase "seat" is reported beside it
    rst = st.get("routing") or {**st, "status": plan.status}
    accepted = (
        rst["status"] == "solved"
        and rst["max_complementarity_residual"] <= TOL
        and rst["max_dynamics_defect"] <= TOL
        and audit.ok
    )
    report.update(_plan_report(plan, model, audit, accepted))
    source = _replay(args, out, model, plan, accepted, report)
    belt = plan_belt(plan, model)
    plot_belt_plan(
        out / "plots.png", model, times, hands, keypoint_path(belt, plan),
        plan_forces(belt, plan), f"belt_drive {scen.name}: keypoint plan ({plan.status})",
        contact_forces=report["planned_contact_force_n"],
    )  # fmt: skip
    report["wall_time_s"] = time.perf_counter() - t0
    write_json(out / "report.json", report)
    _summary(scen, report, rst, audit, source)
    print(files_line(out, _files(out, report)) + f" in {seconds(report['wall_time_s'])}")
    return print_result(*_verdict(report, accepted))


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``plan_belt_drive [--layout NAME | --x2 --y2 --r1 --r2 --belt-length]``.

    Returns the exit code: 0 the plan was solved, audited and routed the belt in MuJoCo; 1 a
    valid request that was not met; 2 bad input, a layout the belt cannot span or one out of
    its reach (one line ``error: ...`` on stderr, before any solve; --debug: traceback).
    """
    return run_main(lambda a: run(parse(a)), argv)
