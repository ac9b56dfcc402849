"""Plan an arm push in joint space, run it in MuJoCo, write plan, report, playback and plots.

Usage: python scripts/plan_arm_pushing.py [--scenario corridor] [--goal X Y THETA] ...
The goal and obstacles are relative to the slider's start (0.05, -0.55) in the arm's base
frame, as in plan_pushing.py. By default the plan runs in MuJoCo open loop (computed torque
on the joint plan) and in closed loop (the push re-planned at --replan-rate, 10 Hz, from the
simulated state, the arm through its kinematics); --open-loop or --closed-loop run one of them.
Writes DIR/{plan.npz, report.json, playback.html, plots.png} (DIR = out/arm_pushing/<name>
or --out). Exit codes: 0 solved, audited and (closed loop) on target; 1 a valid request not
achieved (the last line, ``result: ...``, says why); 2 bad input (one ``error: ...`` line on
stderr; --debug shows the traceback).
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from tasks.arm_pushing.control import closed_loop_defaults
from tasks.arm_pushing.model import ROBOTS, load_model
from tasks.arm_pushing.outputs import make_report, write_outputs
from tasks.arm_pushing.scenarios import SCENARIOS, Scenario, check_reachable
from tasks.arm_pushing.solve import plan as plan_push
from tasks.arm_pushing.validate import run_validation
from tasks.pushing import (
    ClosedLoopBar,
    add_condition_flags,
    check_conditions,
    conditions,
    print_conditions,
)
from toolkit.cli import (
    ArgParser,
    RequestError,
    add_common_flags,
    check_out,
    count,
    files_line,
    print_result,
    run_main,
    seconds,
)
from toolkit.cli_planar import (
    add_push_flags,
    closed_loop_line,
    duration_hint,
    longer_horizon,
    reach_limit,
    replan_options,
)
from toolkit.fileio import write_json

OBSTACLE_HEIGHT = 0.1
"""Height [m] of an obstacle given on the command line (as the point pusher's)."""
TARGET = (0.01, np.radians(3.0))
"""Closed-loop target: final position [m] and heading [rad] errors."""


def parse(argv=None) -> argparse.Namespace:
    """Parse the command line (errors: :class:`RequestError`)."""
    ap = ArgParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="corridor", choices=sorted(SCENARIOS))
    add_push_flags(ap, start="the slider's start (0.05, -0.55) in the base frame", thing="slider")
    ap.add_argument(
        "--no-link-clearance",
        action="store_true",
        help="plan without the arm's clearances (the slider still avoids obstacles)",
    )
    ap.add_argument(
        "--robot",
        choices=ROBOTS,
        default=ROBOTS[0],
        help="which Panda: example-robot-data's URDF (default) or the MuJoCo Menagerie's MJCF "
        "(models/menagerie/panda.xml)",
    )
    ap.add_argument("--open-loop", action="store_true", help="MuJoCo open loop only")
    ap.add_argument("--closed-loop", action="store_true", help="MuJoCo closed loop only")
    add_common_flags(ap, "out/arm_pushing/<scenario>[-<what changed>][-menagerie]")
    add_condition_flags(ap)
    return ap.parse_args(argv)


def _rows(flag: str, given) -> tuple:
    rows = []
    for x, y, h in given or ():
        if not (np.all(np.isfinite([x, y, h])) and h > 0):
            raise RequestError(f"{flag} {x:g} {y:g} {h:g}: needs finite X, Y and HALF_SIZE > 0",
                               flag)  # fmt: skip
        rows.append((x, y, h, OBSTACLE_HEIGHT))
    return tuple(rows)


def scenario_of(args) -> Scenario:
    """The scenario the arguments ask for (its name tells a variant from a built-in).

    --obstacle replaces the scenario's obstacles, --add-obstacle adds to them (as in
    plan_pushing.py); --no-obstacles removes them.
    """
    sc = SCENARIOS[args.scenario]
    changes, tags = {}, []
    if args.goal is not None:
        if not np.all(np.isfinite(args.goal)):
            raise RequestError("--goal must be finite numbers", "--goal")
        changes["goal"] = tuple(args.goal)
        tags.append("goal_" + "_".join(f"{v:g}" for v in args.goal))
    if args.no_obstacles and (args.obstacle or args.add_obstacle):
        raise RequestError("--obstacle and --no-obstacles contradict each other", "--obstacle")
    if args.no_obstacles:
        changes["obstacles"], tags = (), [*tags, "no_obstacles"]
    if args.obstacle:
        changes["obstacles"] = _rows("--obstacle", args.obstacle)
        tags.append(f"obstacles_{len(args.obstacle)}")
    if args.add_obstacle:
        rows = _rows("--add-obstacle", args.add_obstacle)
        changes["obstacles"] = tuple(changes.get("obstacles", sc.obstacles)) + rows
        tags.append(f"add_obstacles_{len(rows)}")
    if args.duration is not None:
        if sc.sequence is not None:
            raise RequestError(f"scenario {sc.name} has free phase durations", "--duration")
        if not (math.isfinite(args.duration) and args.duration > 0):
            raise RequestError(f"{args.duration:g} s; give a duration > 0", "--duration")
        changes["duration"], tags = args.duration, [*tags, f"duration_{args.duration:g}"]
    if args.N is not None:
        if args.N < 2:
            raise RequestError(f"N = {args.N}: a plan needs at least 2 intervals", "--N")
        changes["N"], tags = args.N, [*tags, f"N{args.N}"]
    if args.no_link_clearance:
        changes["link_clearance"], tags = False, [*tags, "no_link_clearance"]
    if args.replan_rate != 10.0:
        tags.append(f"replan_{args.replan_rate:g}hz")
    if args.replan_solver != "ipopt":
        tags.append(f"replan_{args.replan_solver}")
    name = "-".join([sc.name, *tags])
    return replace(sc, name=name, **changes)


def _out_of_reach(out: Path, sc: Scenario, why: str, started: float) -> int:
    """Write the report of a goal the tool cannot reach in time; say the limit and a fix."""
    hint = duration_hint(*_horizon(sc))
    rep = {"task": "arm_pushing", "scenario": sc.name, "status": "out_of_reach", "reason": why,
           "start": list(sc.start), "goal": list(sc.absolute_goal())}  # fmt: skip
    write_json(out / "report.json", rep)
    print(f"{sc.name}: not planned, out of reach: {why}")
    print(files_line(out, ["report.json"], started))
    return print_result(1, f"out of reach: {why}{hint}")


def _print_runs(report: dict) -> None:
    """The open- and closed-loop lines: errors, arm figures, re-plans and what went wrong."""
    for key, label in (("sim", "MuJoCo open loop"), ("closed_loop", "MuJoCo closed loop")):
        r = report.get(key)
        if not r:
            print(f"{label}: not run")
            continue
        print(f"{label}: final error {r['final_position_error_m'] * 100:.2f} cm / "
              f"{np.degrees(r['final_heading_error_rad']):.2f} deg, arm collisions "
              f"{r['arm_collisions']}, torque / limit {r['max_torque_ratio']:.2f}")  # fmt: skip
    cl = report.get("closed_loop")
    if cl:
        print(closed_loop_line(cl))
        print_conditions(cl)


def run(args) -> int:
    """Plan, validate, write the outputs; return the exit code."""
    started = time.perf_counter()
    check_conditions(args)
    sc = scenario_of(args)
    check_reachable(sc)
    options = replan_options(closed_loop_defaults(), args.replan_rate, args.replan_solver)
    robot = "" if args.robot == ROBOTS[0] else f"-{args.robot}"
    out = args.out or Path("out") / "arm_pushing" / f"{sc.name}{robot}"
    check_out(out)
    dist, speed, duration = _horizon(sc)
    why = None if duration is None else reach_limit(dist, speed, duration)
    if why is not None:
        return _out_of_reach(out, sc, why, started)
    model = load_model(sc, robot=args.robot)
    how = (f"mode sequence {' then '.join(sc.faces)}, free durations" if sc.sequence
           else f"N = {sc.N}, {sc.duration:g} s")  # fmt: skip
    print(f"planning {sc.name}: goal {np.round(sc.absolute_goal(), 3).tolist()} [m, m, rad], "
          f"{how} ...", flush=True)  # fmt: skip
    plan = plan_push(sc, model)
    st = plan.stats
    rounds = "" if st.get("rounds") is None else f", {count(st['rounds'], 'rounds')}"
    print(f"{sc.name}: {plan.status} in {seconds(st.get('total_time_s', 0))} "
          f"({count(st.get('iterations'), 'iterations')}{rounds})", flush=True)  # fmt: skip
    both = not (args.open_loop or args.closed_loop)
    sensing, world = conditions(args)
    options = replace(options, sensing=sensing)
    bar = ClosedLoopBar()
    try:
        val = run_validation(plan, sc, model, open_loop=both or args.open_loop,
                             closed_loop=both or args.closed_loop, options=options,
                             log=lambda line: print(line, flush=True), world=world,
                             progress=bar)  # fmt: skip
    finally:
        bar.close()
    report = make_report(sc, model, plan, val.report, replan_rate_hz=args.replan_rate)
    report["robot"] = args.robot
    roll = val.closed_loop if val.closed_loop is not None else val.open_loop
    label = "closed loop" if val.closed_loop is not None else "open loop"
    recs = val.controller.mpc.records if val.controller is not None else None
    runs = {k: r for k, r in (("open loop", val.open_loop), ("closed loop", val.closed_loop))
            if r is not None}  # fmt: skip
    files = write_outputs(out, sc, model, plan, report, roll, html=not args.no_html,
                          replans=recs, label=label, runs=runs,
                          budget_s=options.deadline.time_budget_s)  # fmt: skip
    _print_runs(report)
    print(files_line(out, files, started))
    code, reason = verdict(report, sc)
    return print_result(code, reason)


def _horizon(sc: Scenario) -> tuple[float, float, float | None]:
    """Straight distance to the goal [m], tool speed bound [m/s], duration [s] (None: free)."""
    return float(np.hypot(sc.goal[0], sc.goal[1])), sc.v_max, (
        None if sc.sequence is not None else sc.duration)  # fmt: skip


def _misses(cl: dict) -> list[str]:
    """What a closed loop missed, in words: goal tolerance, arm contacts, joint, torque limits."""
    pos, head = cl["final_position_error_m"], np.degrees(cl["final_heading_error_rad"])
    out = []
    if pos > TARGET[0] or abs(head) > np.degrees(TARGET[1]):
        out.append(f"ends {pos * 100:.2f} cm / {abs(head):.2f} deg from the goal (target "
                   f"{TARGET[0] * 100:g} cm / {np.degrees(TARGET[1]):g} deg)")  # fmt: skip
    if cl["arm_collisions"]:
        out.append(f"has arm contacts in {cl['arm_collisions']} steps (target none)")
    if cl["max_joint_limit_violation_rad"] > 0:
        out.append(f"passes a joint limit by {cl['max_joint_limit_violation_rad'] * 1e3:.1f} "
                   "mrad (target none)")  # fmt: skip
    if cl.get("max_torque_ratio", 0.0) > 1.0:
        out.append(f"asks for {cl['max_torque_ratio']:.2f} x a torque limit (MuJoCo clips it; "
                   "target within the limits)")  # fmt: skip
    return out


def verdict(report: dict, sc: Scenario | None = None) -> tuple[int, str]:
    """0 when solved, audited and (if run) the closed loop on target; else 1; and why.

    Args:
        report: The run's report.
        sc: The scenario (for a longer horizon's hint when the plan is not solved).
    """
    if report["status"] != "solved":
        audit = report.get("audit") or {}
        why = f": {audit['reason']}" if audit.get("reason") else ""
        hint = longer_horizon(*_horizon(sc)) if sc is not None and report["status"] in (
            "infeasible", "max_iterations") else ""  # fmt: skip
        return 1, f"plan status {report['status']}{why}{hint}"
    cl = report.get("closed_loop")
    if cl:
        misses = _misses(cl)
        if misses:
            return 1, f"the closed loop missed its target: it {' and '.join(misses)}"
        return 0, "solved, audit passed, closed loop on target"
    return 0, "solved, audit passed (closed loop not run)"


def main(argv=None) -> int:
    """The runner: exit 0 / 1 / 2 (see the module docstring)."""
    return run_main(lambda a: run(parse(a)), argv)
