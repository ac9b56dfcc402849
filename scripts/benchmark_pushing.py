"""Pushing benchmark: built-in scenarios and seeded random goals, solves and open-loop replays.

Per built-in scenario: median solve time, iterations, residuals, min clearance, and the
open-loop MuJoCo replay errors with the scene's c/mu and with c/mu calibrated to MuJoCo. Then
the solve rate and replay errors of `random_tasks(20, seed=0)`. Picked up by
scripts/benchmark.py (section "pushing"); alone it writes out/benchmark_pushing.json
and the page docs/benchmarks/pushing.md.

Usage: python scripts/benchmark_pushing.py [--repeats 3] [--n-random 20] [--seed 0]
"""

from __future__ import annotations

import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from tasks.pushing import (
    SCENARIOS,
    PushingScene,
    Scenario,
    calibrate,
    clearance,
    load_model,
    pusher_reference,
    random_tasks,
    replay,
)
from tasks.pushing import plan as plan_push
from tasks.pushing.request import ArgParser, RequestError, check_out
from toolkit.fileio import write_json
from toolkit.provenance import machine, markdown_table, write_page

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "benchmarks" / "pushing.md"

SIM_KEYS = ("final_position_error_m", "final_heading_error_rad", "rms_position_error_m",
            "max_penetration_m", "contact_agreement")  # fmt: skip


def _replay(task: Scenario, c: float | None, mu: float | None) -> dict:
    """Plan with the given c/mu (None: the scene's), replay open loop in the task's scene."""
    t = replace(task, c=c, mu_pusher=mu)
    scene = load_model(task)
    plan = plan_push(t, scene)
    if not plan.success:
        return {"status": plan.status}
    _, rep = replay(scene, pusher_reference(plan, t, scene.params))
    return {"status": plan.status, **{k: rep[k] for k in SIM_KEYS}}


def scenario_row(task: Scenario, repeats: int, cal) -> dict:
    """Solve figures (median over repeats) and the two open-loop replays of one task."""
    scene = load_model(task)
    times, plan = [], None
    for _ in range(repeats):
        plan = plan_push(task, scene)
        times.append(plan.stats["solve_time_s"])
    st = plan.stats
    row = {
        "scenario": task.name,
        "status": plan.status,
        "solve_time_s": statistics.median(times),
        "solve_time_max_s": max(times),
        "iterations": st["iterations"],
        "homotopy_steps": st["homotopy_steps"],
        "attempts": st["attempts"],
        "max_dynamics_defect": st["max_dynamics_defect"],
        "max_complementarity_residual": st["max_complementarity_residual"],
        "duration_s": plan.duration,
        "min_clearance_m": None,
        "sim_scene": None,
        "sim_calibrated": None,
    }
    if plan.success:
        ref = pusher_reference(plan, task, scene.params)
        row["min_clearance_m"] = clearance(ref, task, scene.params)
        _, rep = replay(scene, ref)
        row["sim_scene"] = {k: rep[k] for k in SIM_KEYS}
        row["sim_calibrated"] = _replay(task, cal.c, cal.mu_pusher)
    return row


def _fmt_sim(sim: dict | None) -> str:
    if not sim or "final_position_error_m" not in sim:
        return "   -   "
    return (f"{sim['final_position_error_m'] * 100:5.1f} cm/"
            f"{np.degrees(sim['final_heading_error_rad']):5.1f} deg")  # fmt: skip


def random_section(n: int, seed: int, cal) -> dict:
    """Solve rate, solve times and open-loop errors (scene and calibrated c/mu) of random goals."""
    rows = []
    for task in random_tasks(n, seed):
        scene = load_model(task)
        plan = plan_push(task, scene)
        st = plan.stats
        ok = plan.success and st["max_complementarity_residual"] <= 1e-6
        row = {"name": task.name, "goal": list(task.goal), "face": task.faces[0],
               "solved": bool(ok), "status": plan.status, "solve_time_s": st["solve_time_s"],
               "iterations": st["iterations"], "min_clearance_m": None, "sim_scene": None,
               "sim_calibrated": None}  # fmt: skip
        if ok:
            ref = pusher_reference(plan, task, scene.params)
            row["min_clearance_m"] = clearance(ref, task, scene.params)
            _, rep = replay(scene, ref)
            row["sim_scene"] = {k: rep[k] for k in SIM_KEYS}
            row["sim_calibrated"] = _replay(task, cal.c, cal.mu_pusher)
        rows.append(row)
        print(f"    {task.name:12s} {task.faces[0]:6s} {plan.status:10s} "
              f"{st['solve_time_s']:5.2f} s  scene {_fmt_sim(row['sim_scene'])}  "
              f"calibrated {_fmt_sim(row['sim_calibrated'])}", flush=True)  # fmt: skip

    def med(key, which):
        vals = [r[which][key] for r in rows if r[which] and key in r[which]]
        return float(np.median(vals)) if vals else None

    solved = [r for r in rows if r["solved"]]
    return {
        "n": n,
        "seed": seed,
        "solve_rate": len(solved) / n,
        "solve_time_median_s": float(np.median([r["solve_time_s"] for r in rows])),
        "solve_time_max_s": float(max(r["solve_time_s"] for r in rows)),
        "min_clearance_m": min(
            (r["min_clearance_m"] for r in solved if r["min_clearance_m"] is not None),
            default=None,
        ),
        "median_final_position_error_m": {
            w: med("final_position_error_m", f"sim_{w}") for w in ("scene", "calibrated")
        },  # fmt: skip
        "median_final_heading_error_rad": {
            w: med("final_heading_error_rad", f"sim_{w}") for w in ("scene", "calibrated")
        },  # fmt: skip
        "rows": rows,
    }


def run(repeats: int = 3, n_random: int = 20, seed: int = 0) -> dict:
    """The pushing section of the benchmark (a few minutes on 2 shared cores)."""
    t0 = time.perf_counter()
    cal = calibrate(PushingScene())
    par = PushingScene().params
    print(f"  calibration: c {cal.c:.4f} m, mu_pusher {cal.mu_pusher:.3f} "
          f"(scene {par.c:.4f} m, {par.mu_pusher:.3f})")  # fmt: skip
    rows = []
    for name, task in SCENARIOS.items():
        row = scenario_row(task, repeats, cal)
        rows.append(row)
        clear = row["min_clearance_m"]
        print(f"  {name:14s} {row['status']:8s} solve {row['solve_time_s']:6.3f} s "
              f"it {row['iterations']:4d} res {row['max_complementarity_residual']:.0e} "
              f"clear {'   -   ' if clear is None else f'{clear * 1000:5.1f} mm'}  scene "
              f"{_fmt_sim(row['sim_scene'])}  calibrated {_fmt_sim(row['sim_calibrated'])}",
              flush=True)  # fmt: skip
    print(f"  random goals (n={n_random}, seed={seed}):")
    rnd = random_section(n_random, seed, cal)
    print(f"  random: solve rate {rnd['solve_rate']:.0%}, median solve "
          f"{rnd['solve_time_median_s']:.2f} s, median final error scene "
          f"{rnd['median_final_position_error_m']['scene']} m, calibrated "
          f"{rnd['median_final_position_error_m']['calibrated']} m")  # fmt: skip
    return {
        "calibration": {
            "c": cal.c,
            "mu_pusher": cal.mu_pusher,
            "scene_c": PushingScene().params.c,
            "scene_mu_pusher": PushingScene().params.mu_pusher,
        },  # fmt: skip
        "repeats": repeats,
        "scenarios": rows,
        "random": rnd,
        "wall_s": time.perf_counter() - t0,
    }


def _sim(sim: dict | None) -> str:
    if not sim or "final_position_error_m" not in sim:
        return "-"
    return (f"{100 * sim['final_position_error_m']:.1f} cm / "
            f"{np.degrees(sim['final_heading_error_rad']):.0f}°")  # fmt: skip


def _mm(x) -> str:
    return "-" if x is None else f"{1e3 * x:.1f}"


def page_sections(res: dict) -> list[tuple[str, str]]:
    """The page: calibration, one row per built-in scenario, the random goals."""
    cal = res["calibration"]
    calib = (
        f"c and μ of the pusher fitted to MuJoCo (`tasks.pushing.calibrate`): c "
        f"{cal['c']:.4f} m, μ {cal['mu_pusher']:.3f} (the scene's: {cal['scene_c']:.4f} m, "
        f"{cal['scene_mu_pusher']:.3f}). Open-loop replays below are the plan's pusher path "
        "played in MuJoCo without feedback, planned with the scene's values and with the "
        "calibrated ones."
    )
    head = ("scenario", "status", "median solve [s]", "max solve [s]", "iterations",
            "homotopy steps", "complementarity residual", "min clearance [mm]",
            "open loop, scene c/μ", "open loop, calibrated")  # fmt: skip
    rows = [(r["scenario"], r["status"], f"{r['solve_time_s']:.3f}", f"{r['solve_time_max_s']:.3f}",
             r["iterations"], r["homotopy_steps"], f"{r['max_complementarity_residual']:.0e}",
             _mm(r["min_clearance_m"]), _sim(r["sim_scene"]), _sim(r["sim_calibrated"]))
            for r in res["scenarios"]]  # fmt: skip
    rnd = res["random"]
    pos, head_err = rnd["median_final_position_error_m"], rnd["median_final_heading_error_rad"]

    def med(w: str) -> str:
        if pos[w] is None:
            return "-"
        return f"{100 * pos[w]:.1f} cm / {np.degrees(head_err[w]):.0f}°"

    summary = (
        f"`random_tasks({rnd['n']}, seed={rnd['seed']})`: solve rate "
        f"**{rnd['solve_rate']:.0%}**, median solve {rnd['solve_time_median_s']:.2f} s (max "
        f"{rnd['solve_time_max_s']:.2f} s), least clearance {_mm(rnd['min_clearance_m'])} mm; "
        f"median open-loop end error {med('scene')} (scene c/μ), {med('calibrated')} "
        "(calibrated)."
    )
    rrows = [(r["name"], ", ".join(f"{g:.3f}" for g in r["goal"]), r["face"], r["status"],
              f"{r['solve_time_s']:.2f}", r["iterations"], _mm(r["min_clearance_m"]),
              _sim(r["sim_scene"]), _sim(r["sim_calibrated"])) for r in rnd["rows"]]  # fmt: skip
    rhead = ("goal", "x, y [m], θ [rad]", "face", "status", "solve [s]", "iterations",
             "min clearance [mm]", "open loop, scene c/μ", "open loop, calibrated")  # fmt: skip
    return [
        ("Calibration", calib),
        (f"Built-in scenarios (solve times: median of {res['repeats']})",
         markdown_table(head, rows)),
        ("Random goals", summary + "\n\n" + markdown_table(rhead, rrows)),
    ]  # fmt: skip


def main(argv=None) -> int:
    """Run the benchmark; 0 when written, 2 for bad arguments (one ``error:`` line)."""
    ap = ArgParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="solves per scenario (median time)")
    ap.add_argument("--n-random", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "benchmark_pushing.json")
    ap.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    try:
        args = ap.parse_args(argv)
        if args.repeats < 1 or args.n_random < 0 or args.seed < 0:
            raise RequestError("--repeats must be >= 1, --n-random and --seed >= 0",
                               "--repeats / --n-random / --seed")  # fmt: skip
        check_out(args.out.parent)
    except RequestError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    started = machine()
    result = run(args.repeats, args.n_random, args.seed)
    write_json(args.out, result)
    if not args.no_page:
        title = "Pushing: solves and open-loop replays"
        write_page(args.page, title, argv, page_sections(result),
                   program="python scripts/benchmark_pushing.py", started=started)  # fmt: skip
    print(f"wrote {args.out} in {result['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
