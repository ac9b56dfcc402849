"""Plan an arm push in joint space, run it in MuJoCo, write plan, report, playback and plots.

Usage: python scripts/plan_arm_pushing.py [--scenario corridor] [--goal X Y THETA] ...
The goal and obstacles are relative to the slider's start (0.05, -0.55) in the arm's base
frame, as in plan_pushing.py. By default the plan runs in MuJoCo open loop (computed torque
on the joint plan) and in closed loop (the push re-planned at 10 Hz from the simulated state,
the arm through its kinematics); --open-loop or --closed-loop run one of them.
Writes DIR/{plan.npz, report.json, playback.html, plots.png} (DIR = out/arm_pushing/<name>
or --out). Exit codes: 0 solved, audited and (closed loop) on target; 1 a valid request not
achieved (the last line says why); 2 bad input (one `error: ...` line on stderr).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from tasks.arm_pushing.control import closed_loop_defaults
from tasks.arm_pushing.model import load_model
from tasks.arm_pushing.outputs import make_report, write_outputs
from tasks.arm_pushing.scenarios import SCENARIOS, check_reachable
from tasks.arm_pushing.solve import plan as plan_push
from tasks.arm_pushing.validate import run_validation
from tasks.pushing import (
    add_condition_flags,
    check_conditions,
    conditions,
    print_conditions,
)
from toolkit.errors import ToolkitError

OBSTACLE_HEIGHT = 0.1
"""Height [m] of an obstacle given on the command line (as the point pusher's)."""
TARGET = (0.01, np.radians(3.0))
"""Closed-loop target: final position [m] and heading [rad] errors."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: one line, exit 2
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)


def parse(argv=None) -> argparse.Namespace:
    """Parse the command line."""
    ap = _Parser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="corridor", choices=sorted(SCENARIOS))
    ap.add_argument("--goal", nargs=3, type=float, metavar=("X", "Y", "THETA"))
    ap.add_argument("--obstacle", nargs=3, type=float, action="append",
                    metavar=("X", "Y", "HALF_SIZE"), help="square obstacle")  # fmt: skip
    ap.add_argument("--no-obstacles", action="store_true")
    ap.add_argument(
        "--no-link-clearance",
        action="store_true",
        help="plan without the arm's clearances (the slider still avoids obstacles)",
    )
    ap.add_argument("--open-loop", action="store_true")
    ap.add_argument("--closed-loop", action="store_true")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--no-html", action="store_true")
    add_condition_flags(ap)
    ap.add_argument("--debug", action="store_true")
    return ap.parse_args(argv)


def scenario_of(args):
    """The scenario the arguments ask for (its name tells a variant from a built-in)."""
    sc = SCENARIOS[args.scenario]
    changes, tags = {}, []
    if args.goal is not None:
        if not np.all(np.isfinite(args.goal)):
            raise ToolkitError("--goal must be finite numbers")
        changes["goal"] = tuple(args.goal)
        tags.append("goal_" + "_".join(f"{v:g}" for v in args.goal))
    if args.no_obstacles:
        changes["obstacles"], tags = (), [*tags, "no_obstacles"]
    if args.obstacle:
        rows = []
        for x, y, h in args.obstacle:
            if not (np.all(np.isfinite([x, y, h])) and h > 0):
                raise ToolkitError(f"--obstacle {x} {y} {h}: needs finite X, Y and HALF_SIZE > 0")
            rows.append((x, y, h, OBSTACLE_HEIGHT))
        changes["obstacles"] = tuple(changes.get("obstacles", sc.obstacles)) + tuple(rows)
        tags.append(f"obstacles_{len(rows)}")
    if args.no_link_clearance:
        changes["link_clearance"], tags = False, [*tags, "no_link_clearance"]
    name = "-".join([sc.name, *tags])
    return replace(sc, name=name, **changes)


def run(args) -> int:
    """Plan, validate, write the outputs; return the exit code."""
    check_conditions(args)
    sc = scenario_of(args)
    check_reachable(sc)
    out = args.out or Path("out") / "arm_pushing" / sc.name
    model = load_model(sc)
    print(f"planning {sc.name}: goal {np.round(sc.absolute_goal(), 3).tolist()} ...")
    plan = plan_push(sc, model)
    st = plan.stats
    print(f"  {plan.status} in {st.get('total_time_s', 0):.2f} s ({st.get('iterations')} "
          f"iterations, {st.get('rounds')} rounds)")  # fmt: skip
    both = not (args.open_loop or args.closed_loop)
    sensing, world = conditions(args)
    options = replace(closed_loop_defaults(), sensing=sensing)
    val = run_validation(plan, sc, model, open_loop=both or args.open_loop,
                         closed_loop=both or args.closed_loop, options=options, log=print,
                         world=world)  # fmt: skip
    report = make_report(sc, model, plan, val.report)
    roll = val.closed_loop if val.closed_loop is not None else val.open_loop
    label = "closed loop" if val.closed_loop is not None else "open loop"
    recs = val.controller.mpc.records if val.controller is not None else None
    write_outputs(out, sc, model, plan, report, roll, html=not args.no_html, replans=recs,
                  label=label)  # fmt: skip
    for key in ("sim", "closed_loop"):
        r = report.get(key)
        if r:
            print(f"  {key}: {r['final_position_error_m'] * 100:.2f} cm / "
                  f"{np.degrees(r['final_heading_error_rad']):.2f} deg, arm collisions "
                  f"{r['arm_collisions']}, torque ratio {r['max_torque_ratio']:.2f}")  # fmt: skip
    print_conditions(report.get("closed_loop"))
    print(f"wrote {out}/")
    return verdict(report)


def verdict(report: dict) -> int:
    """0 when solved, audited and (if run) the closed loop on target; else 1 with a reason."""
    if report["status"] != "solved":
        print(f"not achieved: plan status {report['status']}")
        return 1
    cl = report.get("closed_loop")
    if cl:
        miss = (cl["final_position_error_m"] > TARGET[0]
                or cl["final_heading_error_rad"] > TARGET[1])  # fmt: skip
        if miss or cl["arm_collisions"] or cl["max_joint_limit_violation_rad"] > 0:
            print("not achieved: the closed loop missed its target (1 cm / 3 deg, no arm "
                  "collision, no joint-limit violation)")  # fmt: skip
            return 1
    return 0


def main(argv=None) -> int:
    """The runner: exit 0 / 1 / 2 (see the module docstring)."""
    args = parse(argv)
    try:
        return run(args)
    except ToolkitError as exc:
        if args.debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2
