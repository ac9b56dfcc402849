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
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tasks.pushing.calibration import Calibration, calibrate  # noqa: E402
from tasks.pushing.closed_loop import run_closed_loop  # noqa: E402
from tasks.pushing.outputs import clearance, write_playback, write_plots  # noqa: E402
from tasks.pushing.problem import (  # noqa: E402
    FACES,
    SCENARIOS,
    pusher_reference,
    scenario,
)
from tasks.pushing.replay import replay  # noqa: E402
from tasks.pushing.scene import Obstacle, PushingScene  # noqa: E402
from tasks.pushing.solve import plan_push, solve_options  # noqa: E402
from toolkit.errors import ToolkitError  # noqa: E402
from toolkit.fileio import write_json  # noqa: E402


def parse(argv=None) -> argparse.Namespace:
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


def make_task(args):
    over = {}
    if args.goal is not None:
        over["goal"] = tuple(args.goal)
    if args.no_obstacles:
        over["obstacles"] = ()
    elif args.obstacle:
        over["obstacles"] = tuple(Obstacle(x, y, h) for x, y, h in args.obstacle)
    if args.face is not None:
        over["faces"] = (args.face,)
    if args.N is not None:
        over["N"] = args.N
    return scenario(args.scenario, **over)


def progress(entry: dict) -> None:
    res = entry.get("residual", float("nan"))
    print(
        f"  homotopy {entry['step']:2d}/{entry['steps_planned']}: delta={entry['delta']:.0e} "
        f"{entry['status']:<10s} {entry['iterations']:4d} it  residual={res:.1e}  "
        f"{entry['time_s']:.2f} s",
        flush=True,
    )


def main(argv=None) -> int:
    args = parse(argv)
    t_start = time.perf_counter()
    try:
        task = make_task(args)
        out = args.out or Path("out/pushing") / task.name
        out.mkdir(parents=True, exist_ok=True)
        scene = task.scene()
        cal = None
        if args.calibration == "fit":
            cal = calibrate(PushingScene())  # obstacle-free: the strokes start at the origin
            cal.save(Path("out/pushing/calibration.json"))
        elif args.calibration == "file":
            cal = Calibration.load(Path("out/pushing/calibration.json"))
        if cal is not None:
            task.c, task.mu_pusher = cal.c, cal.mu_pusher
        opts = solve_options(progress=progress, reformulation=args.reformulation)
        plan = plan_push(task, scene.params, opts)
    except ToolkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    plan.meta.update(task="pusher_slider", scenario=task.name, goal=list(task.goal),
                     obstacles=[[o.x, o.y, o.half_x] for o in task.obstacles],
                     faces=list(task.faces), c=task.c or scene.params.c,
                     mu_pusher=task.mu_pusher or scene.params.mu_pusher)  # fmt: skip
    plan.save(out / "plan.npz")
    st = plan.stats
    report = {
        "task": "pusher_slider",
        "scenario": task.name,
        "status": plan.status,
        "solve_time_s": st.get("solve_time_s"),
        "iterations": st.get("iterations"),
        "homotopy_steps": st.get("homotopy_steps"),
        "attempts": st.get("attempts"),
        "max_dynamics_defect": st.get("max_dynamics_defect"),
        "max_complementarity_residual": st.get("max_complementarity_residual"),
        "min_clearance_m": None,
        "calibration": None if cal is None else cal.__dict__,
        "sim": None,
        "closed_loop": None,
    }
    rollout = ref = closed = ctrl = None
    if plan.success:
        ref = pusher_reference(plan, task, scene.params)
        report["min_clearance_m"] = clearance(ref, task, scene.params)
        if not args.no_sim and not args.closed_loop:
            rollout, report["sim"] = replay(scene, ref)
        if not args.no_sim and not args.open_loop:
            print("closed loop: re-planning in MuJoCo ...", flush=True)
            closed, report["closed_loop"], ctrl = run_closed_loop(task, scene, plan)
    write_json(out / "report.json", report)
    if plan.success:
        replans = ctrl.rh.records if ctrl is not None else None
        write_plots(out / "plots.png", plan, task, ref, rollout, closed, replans)
        if not args.no_html:
            write_playback(out / "playback.html", scene, ref, rollout, closed)
    sim = report["sim"] or {}
    cl = report["closed_loop"] or {}
    print(
        f"{task.name}: {plan.status} in {st.get('solve_time_s', 0):.2f} s, "
        f"{st.get('iterations')} it, {st.get('homotopy_steps')} homotopy steps"
    )
    clear = report["min_clearance_m"] if report["min_clearance_m"] is not None else np.nan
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
    print(f"wrote {out}/{{plan.npz, report.json, playback.html, plots.png}} in "
          f"{time.perf_counter() - t_start:.1f} s")  # fmt: skip
    return 0 if plan.success else 1


if __name__ == "__main__":
    sys.exit(main())
