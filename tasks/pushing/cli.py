"""Plan a push around obstacles, run it in MuJoCo, write plan, report, playback and plots.

Usage: python scripts/plan_pushing.py [--scenario corridor] [--goal X Y THETA] ...
By default the plan is executed in MuJoCo twice: open loop (the planned pusher path) and in
closed loop (re-planning from the simulated slider pose at 10 Hz); `--open-loop` or
`--closed-loop` run only one of them, `--no-sim` none.
Writes DIR/{plan.npz, report.json, playback.html, plots.png} (and estimate.npz, the closed
loop's slider estimate, covariance, true and measured poses): DIR = out/pushing/<scenario>
for a built-in scenario, out/pushing/<scenario>-<what changed> for a variant (e.g.
corridor-goal_0.4_0.5_0), or --out.
A plan whose slider enters an obstacle between grid nodes (the Coal audit, 10x finer than the
grid) is re-solved with a larger margin, at most twice (--no-repair keeps it as it is).
Exit codes: 0 solved, audit passed (clearance between nodes, residuals, bounds) and the
closed loop (if run) on target; 1 a valid request not achieved (the last line says why);
2 bad input (one `error: ...` line on stderr; --debug shows the traceback).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from tasks.pushing.calibration import Calibration, calibrate
from tasks.pushing.closed_loop import ClosedLoopOptions
from tasks.pushing.closed_loop_options import closed_loop_defaults
from tasks.pushing.geometry import FACES, as_row, squares
from tasks.pushing.model import TABLE_GEOM, PushingScene, load_model
from tasks.pushing.outputs import plan_meta, report, write_estimate, write_playback
from tasks.pushing.problem import check_feasible, solve_options
from tasks.pushing.progress import ClosedLoopBar, homotopy_printer
from tasks.pushing.request import (
    ArgParser,
    RequestError,
    add_condition_flags,
    check_args,
    check_on_table,
    check_out,
    check_scenario,
    conditions,
    reach_reason,
    request_record,
    variant_name,
)
from tasks.pushing.scenarios import SCENARIOS, Scenario, scenario
from tasks.pushing.sim import Mismatch
from tasks.pushing.solve import plan as plan_push
from tasks.pushing.summary import print_summary, verdict
from tasks.pushing.validate import Validation, run_validation
from toolkit.cli import add_common_flags, files_line, print_result, run_main
from toolkit.cli_planar import add_push_flags, duration_hint, longer_horizon, replan_options
from toolkit.errors import InfeasibleError, ToolkitError
from toolkit.fileio import write_json
from toolkit.provenance import command_line, versions

CALIBRATION_FILE = Path("out/pushing/calibration.json")
DEFAULTS = {"reformulation": "penalty", "calibration": "scene", "no_repair": False}
"""Options that are not scenario fields, at their defaults (a change names a variant)."""


def parse(argv=None) -> argparse.Namespace:
    """Parse the command line of plan_pushing (errors: :class:`RequestError`)."""
    ap = ArgParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="corridor", choices=sorted(SCENARIOS))
    add_push_flags(
        ap, start="the table origin (the slider starts at the scenario's start)", thing="slider"
    )
    ap.add_argument("--face", choices=FACES, help="pushed face (single-phase scenarios)")
    ap.add_argument(
        "--reformulation",
        default=DEFAULTS["reformulation"],
        choices=["per_pair", "per_step", "penalty"],
    )
    ap.add_argument(
        "--calibration",
        choices=["scene", "fit", "file"],
        default=DEFAULTS["calibration"],
        help="planner c, mu: from the scene (default), fitted to MuJoCo now, or "
        "from out/pushing/calibration.json",
    )
    ap.add_argument("--no-sim", action="store_true", help="plan only")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--open-loop", action="store_true", help="MuJoCo replay open loop only")
    mode.add_argument(
        "--closed-loop",
        action="store_true",
        help="MuJoCo run in closed loop only (re-planning at --replan-rate)",
    )
    ap.add_argument(
        "--no-repair",
        action="store_true",
        help="keep a plan unsafe between nodes (default: re-solve with a margin)",
    )
    add_condition_flags(ap)
    add_common_flags(ap, "out/pushing/<variant>")
    return ap.parse_args(argv)


def closed_loop_options(args: argparse.Namespace) -> tuple[ClosedLoopOptions, Mismatch]:
    """The closed loop's settings and the simulated world's mismatch the command line asks for.

    The settings are the point pusher's defaults with the command line's sensing and
    re-plan rate (--replan-rate).
    """
    sensing, world = conditions(args)
    options = replan_options(
        closed_loop_defaults(),
        getattr(args, "replan_rate", 10.0),
        getattr(args, "replan_solver", "ipopt"),
    )
    return replace(options, sensing=sensing), world


def make_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario the command line asks for (a built-in one with fields replaced)."""
    over = {}
    if args.goal is not None:
        over["goal"] = tuple(args.goal)
    base = SCENARIOS[args.scenario]
    if args.no_obstacles:
        over["obstacles"] = ()
    elif args.obstacle:
        over["obstacles"] = squares(args.obstacle)
    if args.add_obstacle:
        given = [as_row(ob) for ob in over.get("obstacles", base.obstacles)]
        over["obstacles"] = squares([*given, *args.add_obstacle])
    if args.duration is not None:
        over["duration"] = args.duration
    if args.face is not None:
        over["faces"] = (args.face,)
    if args.N is not None:
        over["N"] = args.N
    return scenario(args.scenario, **over)


def _calibration(mode: str) -> Calibration | None:
    """The planner's c and mu: none (the scene's), fitted in MuJoCo now, or from the file."""
    if mode == "fit":
        print(f"calibrating c and mu in MuJoCo (written to {CALIBRATION_FILE}) ...", flush=True)
        cal = calibrate(PushingScene())  # obstacle-free: the strokes start at the origin
        cal.save(CALIBRATION_FILE)
        return cal
    if mode == "file":
        try:
            return Calibration.load(CALIBRATION_FILE)
        except ToolkitError as exc:
            raise RequestError(str(exc), "--calibration file") from exc
    return None


def _note_overwrite(out: Path, request: dict) -> None:
    """Say so when ``out`` holds the result of a different request (it is then replaced)."""
    old = out / "report.json"
    if not old.is_file():
        return
    try:
        before = json.loads(old.read_text()).get("request")
    except (ToolkitError, OSError, ValueError, AttributeError):
        before = None
    if before != request:
        print(f"note: {out} holds the result of a different request; replacing it", flush=True)


def prepare(args: argparse.Namespace):
    """Everything checked before solving: the scenario, its variant name, folder and scene."""
    check_args(args)
    task = make_scenario(args)
    check_scenario(task, SCENARIOS[args.scenario])
    name = variant_name(args, DEFAULTS)
    out = args.out or Path("out/pushing") / name
    scene = load_model(task)
    check_on_table(task, scene)
    try:
        check_feasible(task, scene.params)
    except InfeasibleError as exc:
        raise RequestError(str(exc), "--goal / --obstacle") from exc
    check_out(out)
    return task, name, out, scene


def write_outputs(
    out: Path, plan, task: Scenario, scene, val: Validation, html: bool, name: str
) -> list:
    """plots.png and (unless ``html`` is False) playback.html of a solved plan; their names."""
    from tasks.pushing.figure import write_plots

    ctrl = val.controller
    replans = ctrl.records if ctrl is not None else None
    deadline = ctrl.deadline if ctrl is not None else None
    table = scene.model.geom(TABLE_GEOM).size[:2]
    write_plots(
        out / "plots.png",
        plan,
        task,
        scene.params,
        val.reference,
        val.open_loop,
        val.closed_loop,
        replans,
        deadline,
        table,
        val.report.get("audit"),
        title=f"pusher-slider: {name} ({plan.status})",
    )
    if not html:
        return ["plots.png"]
    write_playback(
        out / "playback.html", scene, val.reference, val.open_loop, val.closed_loop, goal=task.goal
    )
    return ["plots.png", "playback.html"]


def _not_attempted(out: Path, task: Scenario, name: str, args, why: str) -> int:
    """Write the report of a request that cannot succeed (not solved) and say why."""
    rep = {
        "task": "pusher_slider",
        "scenario": task.name,
        "variant": name,
        "status": "out_of_reach",
        "reason": why,
        "goal": list(task.goal),
        "start": list(task.start),
        "request": request_record(task, args),
        "command": command_line(args.argv, "plan_pushing"),
        "versions": versions(),
    }
    write_json(out / "report.json", rep)
    print(f"{name}: not solved, out of reach: {why}")
    print(files_line(out, ["report.json"]))
    return print_result(1, f"out of reach: {why}{duration_hint(*_horizon(task))}")


def _horizon(task: Scenario) -> tuple[float, float, float | None]:
    """Straight distance [m], pusher speed bound [m/s] and fixed duration [s] (None: free)."""
    dist = float(np.hypot(task.goal[0] - task.start[0], task.goal[1] - task.start[1]))
    return dist, task.v_max, task.duration if len(task.faces) == 1 else None


def _validate(plan, task: Scenario, scene, args: argparse.Namespace) -> Validation:
    """Audit the plan and run it in MuJoCo as the flags ask (the closed loop with a bar)."""
    sim = not args.no_sim
    bar = ClosedLoopBar()
    options, world = closed_loop_options(args)
    try:
        val = run_validation(
            plan,
            task,
            scene,
            open_loop=sim and not args.closed_loop,
            closed_loop=sim and not args.open_loop,
            options=options,
            log=lambda line: print(line, flush=True),
            progress=bar,
            world=world,
        )
    finally:
        bar.close()
    audit = val.report.get("audit")
    if audit is not None and not audit["passed"]:
        plan.status = audit["status"]
    if val.report.get("closed_loop"):
        val.report["closed_loop"]["replan_rate_hz"] = float(args.replan_rate)
    return val


def solve_validated(task: Scenario, scene, args: argparse.Namespace):
    """Plan (checks, audit, repairs: :func:`tasks.pushing.plan`), then run it in MuJoCo.

    A plan unsafe between nodes is re-solved with a larger margin (none with --no-repair).

    Returns:
        (the scenario finally solved, plan, its status before the audit, validation, repairs).
    """
    opts = solve_options(progress=homotopy_printer(), reformulation=args.reformulation)
    plan = plan_push(task, scene, options=opts, repair=not args.no_repair,
                     log=lambda line: print(line, flush=True))  # fmt: skip
    task = replace(task, margin=plan.stats["margin_m"])
    val = _validate(plan, task, scene, args)
    return task, plan, plan.stats["solver_status"], val, plan.stats["repairs"]


def run(args: argparse.Namespace) -> int:
    """Check, plan, audit, run in MuJoCo, write the outputs; return the exit code."""
    t_start = time.perf_counter()
    task, name, out, scene = prepare(args)
    request = request_record(task, args)
    cal = _calibration(args.calibration)
    if cal is not None:
        task = replace(task, c=cal.c, mu_pusher=cal.mu_pusher)
    _note_overwrite(out, request)
    why = reach_reason(task)
    if why is not None:
        return _not_attempted(out, task, name, args, why)
    how = "minimum time" if task.minimize_time else "free duration"
    print(
        f"planning {name}: push on {' then '.join(task.faces)}, N = {task.N} per phase, "
        + (how if task.duration is None else f"{task.duration:g} s"),
        flush=True,
    )
    task, plan, solver_status, val, repairs = solve_validated(task, scene, args)
    plan.stats["solver_status"] = solver_status
    plan.meta.update(plan_meta(task, scene.params), variant=name)
    code, reason = verdict(plan, val.report, solver_status)
    if repairs and repairs[-1].get("outcome") == "solved" and val.report["audit"]["passed"]:
        reason += f" after {len(repairs)} re-solve(s) with a {task.margin * 1e3:.1f} mm margin"
    extra = {
        "variant": name,
        "solver_status": solver_status,
        "verdict": {"exit_code": code, "reason": reason},
        "request": request,
        "margin_m": task.margin,
        "repairs": repairs,
        "command": command_line(args.argv, "plan_pushing"),
        "versions": versions(),
    }
    if solver_status != "solved":
        extra["durations_s"] = None
    rep = report(plan, task, None if cal is None else cal.__dict__, val.report, extra)
    files = [plan.save(out / "plan.npz").name]
    write_json(out / "report.json", rep)
    files.append("report.json")
    if val.reference is not None:
        files += write_outputs(out, plan, task, scene, val, not args.no_html, name)
    if val.controller is not None:
        files.append(write_estimate(out / "estimate.npz", val.controller.estimator.arrays()).name)
    print_summary(name, task, plan, rep, solver_status)
    print_conditions(rep.get("closed_loop"))
    print(files_line(out, files, t_start))
    if solver_status in ("infeasible", "max_iterations"):
        reason += longer_horizon(*_horizon(task))
    return print_result(code, reason)


def print_conditions(cl: dict | None) -> None:
    """Print the closed loop's conditions, estimate errors and deadline counts (if run)."""
    if not cl:
        return
    noise = cl["pose_noise"]
    print(
        f"closed-loop conditions: pose noise {noise[0] * 1e3:g} mm / {np.degrees(noise[1]):g}"
        f" deg, latency {cl['latency_s']:g} s, friction x{cl['friction_scale']:g}, mass "
        f"x{cl['mass_scale']:g}; estimate ({cl['estimator']}) rms "
        f"{cl['estimate_rms_error_m'] * 1e3:.2f} mm (measurements "
        f"{cl['measurement_rms_error_m'] * 1e3:.2f} mm); {cl['deadline_misses']} deadline "
        f"misses of {cl['replans']} re-plans ({cl['late_plans_used']} used late), "
        f"{cl['late_commands']} late commands of {cl['commands']}"
    )


def _run(argv: list[str]) -> int:
    args = parse(argv)
    args.argv = argv
    return run(args)


def main(argv=None) -> int:
    """Run plan_pushing; exit 0 achieved, 1 valid but not achieved, 2 bad input.

    Errors end in one line ``error: <what> (<where>)`` on stderr (``--debug``: traceback).
    """
    return run_main(_run, argv)
