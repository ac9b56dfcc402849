"""Plan a push around obstacles, run it in MuJoCo, write plan, report, playback and plots.

Usage: python scripts/plan_pushing.py [--scenario corridor] [--goal X Y THETA] ...
By default the plan is executed in MuJoCo twice: open loop (the planned pusher path) and in
closed loop (re-planning from the simulated slider pose at 10 Hz); `--open-loop` or
`--closed-loop` run only one of them, `--no-sim` none.
Writes DIR/{plan.npz, report.json, playback.html, plots.png} (DIR = out/pushing/<scenario>).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from tasks.pushing.calibration import Calibration, calibrate
from tasks.pushing.geometry import FACES, squares
from tasks.pushing.model import PushingScene, load_model
from tasks.pushing.outputs import plan_meta, report, write_playback, write_plots
from tasks.pushing.problem import solve_options
from tasks.pushing.scenarios import SCENARIOS, Scenario, scenario
from tasks.pushing.solve import plan as plan_push
from tasks.pushing.validate import Validation, run_validation
from toolkit.errors import ToolkitError
from toolkit.fileio import write_json

CALIBRATION_FILE = Path("out/pushing/calibration.json")


def parse(argv=None) -> argparse.Namespace:
    """Parse the command line of plan_pushing."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="corridor", choices=sorted(SCENARIOS))
    ap.add_argument("--goal", nargs=3, type=float, metavar=("X", "Y", "THETA"))
    ap.add_argument(
        "--obstacle", nargs=3, type=float, action="append", metavar=("X", "Y", "HALF_SIZE"),
        help="square obstacle (repeatable)",
    )  # fmt: skip
    ap.add_argument("--no-obstacles", action="store_true")
    ap.add_argument("--face", choices=FACES, help="pushed face (single-phase scenarios)")
    ap.add_argument("--N", type=int, help="grid intervals per phase")
    ap.add_argument(
        "--reformulation", default="penalty", choices=["per_pair", "per_step", "penalty"]
    )
    ap.add_argument("--calibration", choices=["scene", "fit", "file"], default="scene",
                    help="planner c, mu: from the scene (default), fitted to MuJoCo now, or "
                    "from out/pushing/calibration.json")  # fmt: skip
    ap.add_argument("--out", type=Path)
    ap.add_argument("--no-sim", action="store_true", help="plan only")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--open-loop", action="store_true", help="MuJoCo replay open loop only")
    mode.add_argument(
        "--closed-loop",
        action="store_true",
        help="MuJoCo run in closed loop only (re-planning at 10 Hz)",
    )
    ap.add_argument("--no-html", action="store_true")
    return ap.parse_args(argv)


def make_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario the command line asks for (a built-in one with fields replaced)."""
    over = {}
    if args.goal is not None:
        over["goal"] = tuple(args.goal)
    if args.no_obstacles:
        over["obstacles"] = ()
    elif args.obstacle:
        over["obstacles"] = squares(args.obstacle)
    if args.face is not None:
        over["faces"] = (args.face,)
    if args.N is not None:
        over["N"] = args.N
    return scenario(args.scenario, **over)


def progress(entry: dict) -> None:
    """Print one homotopy step."""
    res = entry.get("residual", float("nan"))
    print(
        f"  homotopy {entry['step']:2d}/{entry['steps_planned']}: delta={entry['delta']:.0e} "
        f"{entry['status']:<10s} {entry['iterations']:4d} it  residual={res:.1e}  "
        f"{entry['time_s']:.2f} s",
        flush=True,
    )


def _calibration(mode: str) -> Calibration | None:
    """The planner's c and mu: none (the scene's), fitted in MuJoCo now, or from the file."""
    if mode == "fit":
        cal = calibrate(PushingScene())  # obstacle-free: the strokes start at the origin
        cal.save(CALIBRATION_FILE)
        return cal
    if mode == "file":
        return Calibration.load(CALIBRATION_FILE)
    return None


def print_summary(task: Scenario, plan, rep: dict) -> None:
    """Print the solve, open-loop and closed-loop lines of a run."""
    st = plan.stats
    sim, cl = rep["sim"] or {}, rep["closed_loop"] or {}
    print(
        f"{task.name}: {plan.status} in {st.get('solve_time_s', 0):.2f} s, "
        f"{st.get('iterations')} it, {st.get('homotopy_steps')} homotopy steps"
    )
    clear = rep["min_clearance_m"] if rep["min_clearance_m"] is not None else np.nan
    print(
        f"residuals: dynamics {st.get('max_dynamics_defect', np.nan):.1e}, complementarity "
        f"{st.get('max_complementarity_residual', np.nan):.1e}; min clearance "
        f"{clear:.4f} m"
    )
    if sim:
        print(
            f"MuJoCo open loop: final error {sim['final_position_error_m'] * 100:.2f} cm / "
            f"{np.degrees(sim['final_heading_error_rad']):.1f} deg, rms "
            f"{sim['rms_position_error_m'] * 100:.2f} cm"
        )
        print(
            f"penetration {sim['max_penetration_m'] * 1000:.1f} mm, contact agreement "
            f"{sim['contact_agreement']:.2f}"
        )
    else:
        print("MuJoCo open loop: not run")
    if cl:
        print(
            f"MuJoCo closed loop: final error {cl['final_position_error_m'] * 100:.2f} cm / "
            f"{np.degrees(cl['final_heading_error_rad']):.1f} deg, penetration "
            f"{cl['max_penetration_m'] * 1000:.1f} mm; {cl['replans']} re-plans at "
            f"{cl['control_rate_hz']:.0f} Hz, median {cl['replan_time_median_s'] * 1e3:.0f} ms, "
            f"max {cl['replan_time_max_s'] * 1e3:.0f} ms, {cl['fallbacks']} fallbacks"
        )
    else:
        print("MuJoCo closed loop: not run")


def write_outputs(out: Path, plan, task: Scenario, scene, val: Validation, html: bool) -> None:
    """plots.png and playback.html of a solved plan."""
    replans = val.controller.rh.records if val.controller is not None else None
    write_plots(out / "plots.png", plan, task, val.reference, val.open_loop, val.closed_loop,
                replans)  # fmt: skip
    if html:
        write_playback(out / "playback.html", scene, val.reference, val.open_loop,
                       val.closed_loop)  # fmt: skip


def main(argv=None) -> int:
    """Run plan_pushing; return 0 for a solved plan, 1 for a failed solve, 2 for bad input."""
    args = parse(argv)
    t_start = time.perf_counter()
    try:
        task = make_scenario(args)
        out = args.out or Path("out/pushing") / task.name
        out.mkdir(parents=True, exist_ok=True)
        scene = load_model(task)
        cal = _calibration(args.calibration)
        if cal is not None:
            task = replace(task, c=cal.c, mu_pusher=cal.mu_pusher)
        opts = solve_options(progress=progress, reformulation=args.reformulation)
        plan = plan_push(task, scene, opts)
    except ToolkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    plan.meta.update(plan_meta(task, scene.params))
    plan.save(out / "plan.npz")
    sim = not args.no_sim
    val = run_validation(plan, task, scene, open_loop=sim and not args.closed_loop,
                         closed_loop=sim and not args.open_loop,
                         log=lambda line: print(line, flush=True))  # fmt: skip
    rep = report(plan, task, None if cal is None else cal.__dict__, val.report)
    write_json(out / "report.json", rep)
    if plan.success:
        write_outputs(out, plan, task, scene, val, html=not args.no_html)
    print_summary(task, plan, rep)
    print(f"wrote {out}/{{plan.npz, report.json, playback.html, plots.png}} in "
          f"{time.perf_counter() - t_start:.1f} s")  # fmt: skip
    return 0 if plan.success else 1
