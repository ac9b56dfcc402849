"""Benchmark section: closed-loop pushing in MuJoCo per built-in scenario and over random goals.

For every task: the nominal plan, its open-loop MuJoCo replay and the closed-loop (re-planning)
rollout; final position/heading errors, penetration, re-plan times and fallbacks. ``run()``
returns the rows; ``python scripts/benchmark_closed_loop.py`` prints them.

``python scripts/benchmark_closed_loop.py --conditions`` runs the section of a real cell: the
corridor and 20 random goals in closed loop under clean sensing, pose noise (2 mm, 1°), noise
+ 0.1 s latency, and noise + latency with MuJoCo's friction x0.8, x1.2 or mass x1.2
(:data:`CONDITIONS`), with the wall-time budget of the default controller, and prints one
table (rows also in out/benchmark_closed_loop_conditions.json, written after every condition).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from tasks import pushing as ps
from tasks.pushing.closed_loop_options import DEFAULT_RATE_HZ
from tasks.pushing.replan_paths import SIDE_BY_SIDE_FILE, run_side_by_side, side_by_side_sections
from tasks.pushing.summary import HEADING_TOL_DEG as HEAD_TOL_DEG
from tasks.pushing.summary import POSITION_TOL as POS_TOL
from toolkit.cli import ArgParser, RequestError
from toolkit.control.realtime import REPLAN_SOLVERS
from toolkit.control.replanning import WARM_STARTS
from toolkit.fileio import write_json
from toolkit.provenance import machine, markdown_table, write_page

SCENARIOS = ("straight", "slipping", "corridor", "min_time", "mode_sequence")
RANDOM_GOALS = 20


def row(task, rate_hz: float = DEFAULT_RATE_HZ) -> dict:
    """Nominal solve, open-loop and closed-loop replay of one task (re-planning at rate_hz)."""
    scene = ps.load_model(task)
    plan = ps.plan(task, scene)
    out = {
        "task": task.name,
        "goal": list(task.goal),
        "status": plan.status,
        "solve_time_s": plan.stats["solve_time_s"],
    }
    if not plan.success:
        return out
    _, ol = ps.replay(scene, ps.pusher_reference(plan, task, scene.params))
    t0 = time.perf_counter()
    _, cl, _ = ps.run_closed_loop(task, scene, plan, ps.closed_loop_defaults().at_rate(rate_hz))
    out.update(
        open_loop_position_error_m=ol["final_position_error_m"],
        open_loop_heading_error_deg=float(np.degrees(ol["final_heading_error_rad"])),
        closed_loop_position_error_m=cl["final_position_error_m"],
        closed_loop_heading_error_deg=float(np.degrees(cl["final_heading_error_rad"])),
        closed_loop_max_penetration_m=cl["max_penetration_m"],
        replans=cl["replans"],
        replan_time_median_s=cl["replan_time_median_s"],
        replan_time_max_s=cl["replan_time_max_s"],
        fallbacks=cl["fallbacks"],
        control_rate_hz=cl["control_rate_hz"],
        rollout_wall_s=time.perf_counter() - t0,
    )
    out["within_target"] = bool(
        cl["final_position_error_m"] <= POS_TOL
        and out["closed_loop_heading_error_deg"] <= HEAD_TOL_DEG
        and cl["max_penetration_m"] == 0.0
    )
    return out


def _print(r: dict) -> None:
    if "closed_loop_position_error_m" not in r:
        print(f"  {r['task']:24s} nominal plan {r['status']}")
        return
    print(
        f"  {r['task']:24s} open loop {100 * r['open_loop_position_error_m']:6.2f} cm "
        f"{r['open_loop_heading_error_deg']:6.1f}° | closed loop "
        f"{100 * r['closed_loop_position_error_m']:5.2f} cm "
        f"{r['closed_loop_heading_error_deg']:5.2f}° pen {r['closed_loop_max_penetration_m']:.4f}"
        f" | re-plan median {1e3 * r['replan_time_median_s']:.0f} ms max "
        f"{1e3 * r['replan_time_max_s']:.0f} ms, {r['fallbacks']}/{r['replans']} fallbacks"
    )


def run(random_goals: int = RANDOM_GOALS, rate_hz: float = DEFAULT_RATE_HZ) -> dict:
    """Rows per built-in scenario and per random goal, with the counts within target."""
    scen = []
    for name in SCENARIOS:
        scen.append(row(ps.scenario(name), rate_hz))
        _print(scen[-1])
    rand = []
    if random_goals:
        for task in ps.random_tasks(random_goals, seed=0):
            rand.append(row(task, rate_hz))
            _print(rand[-1])
    ok = [r for r in rand if r.get("within_target")]
    return {
        "scenarios": scen,
        "random": rand,
        "random_within_target": len(ok),
        "random_count": len(rand),
        "targets": {"position_m": POS_TOL, "heading_deg": HEAD_TOL_DEG},
    }


NOISE = (0.002, float(np.radians(1.0)))
"""Pose noise of the section: 2 mm per axis, 1° [m, rad]."""
CONDITIONS = {
    "clean": {},
    "noise": {"pose_noise": NOISE},
    "noise+latency": {"pose_noise": NOISE, "latency": 0.1},
    "noise+latency+friction x0.8": {"pose_noise": NOISE, "latency": 0.1, "friction_scale": 0.8},
    "noise+latency+friction x1.2": {"pose_noise": NOISE, "latency": 0.1, "friction_scale": 1.2},
    "noise+latency+mass x1.2": {"pose_noise": NOISE, "latency": 0.1, "mass_scale": 1.2},
}
"""Closed-loop conditions of the section (fields of tasks.pushing.Sensing and Mismatch)."""
WORLD = ("friction_scale", "mass_scale")
"""The condition fields that describe the simulated world (tasks.pushing.Mismatch)."""
TARGET_CONDITIONS = ("noise+latency+friction x0.8", "noise+latency+friction x1.2")
"""The conditions the issue's targets name: run first (the table keeps CONDITIONS' order)."""
CORRIDOR_TOL = (0.015, 4.0)
"""Target of the corridor under noise, latency and friction mismatch [m, deg] (issue #12)."""
CONDITIONS_FILE = Path("out/benchmark_closed_loop_conditions.json")


def _closed_loop_row(task, scene, plan, cond: dict, seed: int, budget, controller: dict,
                     rate_hz: float = DEFAULT_RATE_HZ) -> dict:  # fmt: skip
    world = ps.Mismatch(**{k: v for k, v in cond.items() if k in WORLD})
    sensing = {k: v for k, v in cond.items() if k not in WORLD}
    opts = ps.closed_loop_defaults().changed(seed=seed, **sensing).at_rate(rate_hz)
    opts = opts.changed(**controller)
    if budget != "default":
        opts = opts.changed(time_budget_s=budget)
    t0 = time.perf_counter()
    _, cl, ctrl = ps.run_closed_loop(task, scene, plan, opts, world=world)
    head = float(np.degrees(cl["final_heading_error_rad"]))
    keys = ("final_position_error_m", "max_penetration_m", "replans", "deadline_misses",
            "late_plans_used", "fallbacks", "late_commands", "commands", "replan_time_median_s",
            "replan_time_max_s", "replan_cpu_time_median_s", "replan_iterations_median",
            "replan_iterations_total", "estimate_rms_error_m",
            "measurement_rms_error_m", "estimate_rms_heading_error_rad",
            "measurement_rms_heading_error_rad")  # fmt: skip
    out = {"task": task.name, **{k: cl[k] for k in keys}, "final_heading_error_deg": head}
    pos_ok = cl["final_position_error_m"] <= POS_TOL
    out["within_target"] = bool(pos_ok and head <= HEAD_TOL_DEG and cl["max_penetration_m"] == 0)
    out["rollout_wall_s"] = time.perf_counter() - t0
    out["replan_cpu_times_s"] = [r.cpu_time_s for r in ctrl.records]
    out["realtime_solved"] = cl["realtime_solved"]
    return out


def _aggregate(name: str, rows: list[dict]) -> dict:
    corridor, rand = rows[0], rows[1:]
    replans = sum(r["replans"] for r in rows)
    misses = sum(r["deadline_misses"] for r in rows)
    times = [r["replan_time_median_s"] for r in rows]
    noisy = [r for r in rows if r["measurement_rms_error_m"] > 0]
    cpus = np.concatenate([r["replan_cpu_times_s"] for r in rows])
    return {
        "replan_cpu_p50_s": float(np.percentile(cpus, 50)),
        "replan_cpu_p95_s": float(np.percentile(cpus, 95)),
        "replan_cpu_max_s": float(np.max(cpus)),
        "realtime_solved": sum(r["realtime_solved"] for r in rows),
        "condition": name,
        "corridor_position_error_m": corridor["final_position_error_m"],
        "corridor_heading_error_deg": corridor["final_heading_error_deg"],
        "corridor_within_issue_target": bool(
            corridor["final_position_error_m"] <= CORRIDOR_TOL[0]
            and corridor["final_heading_error_deg"] <= CORRIDOR_TOL[1]
            and corridor["max_penetration_m"] == 0.0
        ),
        "random_within_target": sum(r["within_target"] for r in rand),
        "random_count": len(rand),
        "penetrating_runs": sum(r["max_penetration_m"] > 0 for r in rows),
        "replans": replans,
        "deadline_misses": misses,
        "deadline_miss_share": misses / replans if replans else 0.0,
        "late_plans_used": sum(r["late_plans_used"] for r in rows),
        "late_commands": sum(r["late_commands"] for r in rows),
        "median_of_run_median_replan_s": float(np.median(times)),
        "max_replan_s": max(r["replan_time_max_s"] for r in rows),
        "median_of_run_median_replan_cpu_s": float(
            np.median([r["replan_cpu_time_median_s"] for r in rows])
        ),
        "estimate_rms_error_m": float(np.mean([r["estimate_rms_error_m"] for r in noisy]))
        if noisy else 0.0,
        "measurement_rms_error_m": float(np.mean([r["measurement_rms_error_m"] for r in noisy]))
        if noisy else 0.0,
    }  # fmt: skip


def _table(summary: list[dict]) -> str:
    head = ("condition", "corridor cm / deg", "random within 2 cm / 5 deg", "penetrating runs",
            "deadline misses / re-plans", "late plans used", "late commands",
            "median re-plan ms (CPU)", "max re-plan ms", "re-plan CPU p50 / p95 / max ms",
            "estimate rms mm (raw)")  # fmt: skip
    rows = [(a["condition"],
             f"{100 * a['corridor_position_error_m']:.2f} / {a['corridor_heading_error_deg']:.1f}",
             f"{a['random_within_target']}/{a['random_count']}", a["penetrating_runs"],
             f"{a['deadline_misses']}/{a['replans']} ({100 * a['deadline_miss_share']:.1f}%)",
             a["late_plans_used"], a["late_commands"],
             f"{1e3 * a['median_of_run_median_replan_s']:.0f} "
             f"({1e3 * a['median_of_run_median_replan_cpu_s']:.0f})",
             f"{1e3 * a['max_replan_s']:.0f}",
             f"{1e3 * a['replan_cpu_p50_s']:.1f} / {1e3 * a['replan_cpu_p95_s']:.1f} / "
             f"{1e3 * a['replan_cpu_max_s']:.0f}",
             f"{1e3 * a['estimate_rms_error_m']:.2f} ({1e3 * a['measurement_rms_error_m']:.2f})")
            for a in summary]  # fmt: skip
    return markdown_table(head, rows)


def run_conditions(random_goals: int = RANDOM_GOALS, seed: int = 0, out: Path = CONDITIONS_FILE,
                   conditions: dict | None = None, budget="default",
                   controller: dict | None = None,
                   rate_hz: float = DEFAULT_RATE_HZ) -> dict:  # fmt: skip
    """The corridor and random goals in closed loop under each condition; one table.

    Nominal plans are made once per task; every closed loop uses the default controller
    (0.14 s wall budget per re-plan, late plans used from the tick they would be ready; at
    another ``rate_hz`` :meth:`ps.ClosedLoopOptions.at_rate`'s budget), or
    ``budget`` [s] (None: no budget, deterministic: no deadline can be missed), with the
    :class:`ps.ClosedLoopOptions` fields of ``controller`` changed (e.g. ``warm_start``,
    ``N``, ``coarsest_interval_s``; the rest the controller's defaults).
    """
    controller = controller or {}
    tasks = [ps.scenario("corridor"), *ps.random_tasks(random_goals, seed=0)] if random_goals \
        else [ps.scenario("corridor")]  # fmt: skip
    nominal = []
    for task in tasks:
        scene = ps.load_model(task)
        nominal.append((task, scene, ps.plan(task, scene)))
    result = {"conditions": {}, "summary": [], "seed": seed, "time_budget_s": budget,
              "controller": controller, "replan_rate_hz": rate_hz,
              "machine_note": "wall times depend on the machine's load (the budget is wall "
              "clock)"}  # fmt: skip
    conditions = conditions or CONDITIONS
    first = [n for n in TARGET_CONDITIONS if n in conditions]
    for name in first + [n for n in conditions if n not in first]:
        cond = conditions[name]
        rows = []
        for task, scene, plan in nominal:
            if not plan.success:
                rows.append({"task": task.name, "status": plan.status})
                continue
            rows.append(_closed_loop_row(task, scene, plan, cond, seed, budget, controller,
                                         rate_hz))  # fmt: skip
            r = rows[-1]
            print(f"  {name:28s} {r['task']:14s} {100 * r['final_position_error_m']:6.2f} cm "
                  f"{r['final_heading_error_deg']:6.2f} deg pen {r['max_penetration_m']:.4f} | "
                  f"{r['deadline_misses']}/{r['replans']} misses, median "
                  f"{1e3 * r['replan_time_median_s']:.0f} ms, {r['replan_iterations_total']} "
                  f"iterations", flush=True)  # fmt: skip
        ok = [r for r in rows if "replans" in r]
        result["conditions"][name] = rows
        result["summary"].append(_aggregate(name, ok))
        write_json(out, result)
    order = list(conditions)
    result["summary"].sort(key=lambda a: order.index(a["condition"]))
    result["table"] = _table(result["summary"])
    write_json(out, result)
    return result


PAGES = Path(__file__).resolve().parents[1] / "docs" / "benchmarks"


def _cl_cells(r: dict) -> tuple:
    if "closed_loop_position_error_m" not in r:
        return (r["task"], r["status"], *("-",) * 8)
    ol = f"{100 * r['open_loop_position_error_m']:.1f} / {r['open_loop_heading_error_deg']:.0f}"
    cl = (f"{100 * r['closed_loop_position_error_m']:.2f} / "
          f"{r['closed_loop_heading_error_deg']:.1f}")  # fmt: skip
    return (r["task"], r["status"], ol, cl, f"{1e3 * r['closed_loop_max_penetration_m']:.1f}",
            r["replans"], f"{1e3 * r['replan_time_median_s']:.0f}",
            f"{1e3 * r['replan_time_max_s']:.0f}", r["fallbacks"], r["within_target"])  # fmt: skip


def page_sections(result: dict) -> list[tuple[str, str]]:
    """The page of the default run: every built-in scenario and the random goals."""
    head = ("task", "status", "open loop cm / deg", "closed loop cm / deg", "penetration [mm]",
            "re-plans", "median re-plan [ms]", "max re-plan [ms]", "fallbacks",
            "within target")  # fmt: skip
    t = result["targets"]
    target = f"{100 * t['position_m']:g} cm / {t['heading_deg']:g}° without penetration"
    rand = (f"`random_tasks({result['random_count']}, seed=0)`: **{result['random_within_target']}"
            f" of {result['random_count']}** within {target}.\n\n"
            + markdown_table(head, [_cl_cells(r) for r in result["random"]]))  # fmt: skip
    return [("Built-in scenarios (target: " + target + ")",
             markdown_table(head, [_cl_cells(r) for r in result["scenarios"]])),
            ("Random goals", rand)]  # fmt: skip


def conditions_sections(res: dict) -> list[tuple[str, str]]:
    """The page of ``--conditions``: one row per condition, and what the conditions are."""
    budget = res["time_budget_s"]
    budget = "none (deterministic)" if budget is None else "the default controller's"
    text = (f"The corridor and the random goals in closed loop at {res['replan_rate_hz']:g} Hz, "
            f"re-plan wall budget: {budget}; "
            f"measurement noise seed {res['seed']}; controller changes: "
            f"{res['controller'] or 'none'}.\n\n{res['table']}")  # fmt: skip
    conds = markdown_table(
        ("condition", "closed-loop options"),
        [(k, v or "-") for k, v in CONDITIONS.items() if k in res["conditions"]],
    )
    return [("Closed loop under each condition", text), ("Conditions", conds)]  # fmt: skip


def write_closed_loop_page(
    args, result: dict, started: dict, argv: list[str] | None = None
) -> None:
    """Write the page of this run (unless ``--no-page``): one page per mode by default."""
    if args.no_page:
        return
    name = "closed_loop" + ("_conditions" if args.conditions else "")
    name += "_untimed" if args.conditions and args.untimed else ""
    name += f"_{args.replan_rate:g}hz" if args.replan_rate != DEFAULT_RATE_HZ else ""
    name += f"_{args.replan_solver}" if args.replan_solver != "ipopt" else ""
    name += "_compiled" if args.compile else ""
    name = "closed_loop_side_by_side" if args.side_by_side else name
    if args.side_by_side:
        secs = side_by_side_sections(result)
    else:
        secs = conditions_sections(result) if args.conditions else page_sections(result)
    title = "Pushing in closed loop" + (": sensing and plant conditions" if args.conditions else "")
    title = "Pushing re-plans: today's path and the real-time paths" if args.side_by_side else title
    write_page(args.page or PAGES / f"{name}.md", title, argv, secs,
               program="python scripts/benchmark_closed_loop.py", started=started)  # fmt: skip


def _parser() -> ArgParser:
    """The command line (errors raise RequestError: one line, no usage dump)."""
    ap = ArgParser(description=__doc__.splitlines()[0])
    ap.add_argument("--conditions", action="store_true", help="the real-cell section")
    ap.add_argument("--random-goals", type=int, default=RANDOM_GOALS)
    ap.add_argument("--seed", type=int, default=0, help="seed of the measurement noise")
    ap.add_argument("--only", action="append", choices=sorted(CONDITIONS),
                    help="run only this condition (repeatable)")  # fmt: skip
    ap.add_argument(
        "--untimed",
        action="store_true",
        help="no wall-time budget (deterministic; the algorithm, not the machine)",
    )
    ap.add_argument(
        "--warm-start",
        choices=WARM_STARTS,
        default=None,
        help="how re-plans are warm started (default: the point pusher's, previous)",
    )
    ap.add_argument(
        "--horizon",
        type=int,
        default=None,
        metavar="N",
        help="grid intervals of the first re-plans (fewer as the horizon shrinks; "
        "default: the controller's)",
    )
    ap.add_argument("--coarsest-interval", type=float, default=None, metavar="S",
                    help="longest interval of a coarsened re-plan [s] "
                    "(default: the controller's)")  # fmt: skip
    ap.add_argument("--replan-rate", type=float, default=DEFAULT_RATE_HZ, metavar="HZ",
                    help="re-plans per second (budget 35 ms at 25 Hz; default 10, the "
                    "controller's 0.14 s budget)")  # fmt: skip
    ap.add_argument("--replan-solver", choices=REPLAN_SOLVERS, default="ipopt",
                    help="how re-plans are solved (default ipopt, the full MPCC)")  # fmt: skip
    ap.add_argument("--compile", action="store_true",
                    help="with --replan-solver interior: compile its iterations with gcc "
                    "(interior_compile; seconds per structure, before each run)")  # fmt: skip
    ap.add_argument("--side-by-side", action="store_true",
                    help="replay recorded re-plans with each path (the target conditions, or "
                    "--only)")  # fmt: skip
    ap.add_argument("--every", type=int, default=4, metavar="K",
                    help="with --side-by-side: replay every K-th re-plan")  # fmt: skip
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--page", type=Path, default=None, help="Markdown page of the figures "
                    "(default docs/benchmarks/closed_loop[_conditions[_untimed]].md)")  # fmt: skip
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    return ap


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; 0 when done, 2 for bad arguments (one ``error:`` line)."""
    ap = _parser()
    try:
        args = ap.parse_args(argv)
        if not (args.replan_rate > 0 and args.every >= 1):
            raise RequestError("--replan-rate must be > 0 and --every >= 1", "command line")
        if args.compile and (args.side_by_side or args.replan_solver != "interior"):
            raise RequestError("--compile needs --replan-solver interior (and --conditions)",
                               "command line")  # fmt: skip
    except RequestError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    started = machine()
    if args.side_by_side:
        names = args.only or list(TARGET_CONDITIONS)
        conds = {k: CONDITIONS[k] for k in names}
        res = run_side_by_side(args.random_goals, args.replan_rate, args.every, conds,
                               args.seed, args.out or SIDE_BY_SIDE_FILE)  # fmt: skip
        print(res["table"])
        write_closed_loop_page(args, res, started, sys.argv[1:] if argv is None else argv)
    elif args.conditions:
        conds = {k: CONDITIONS[k] for k in args.only} if args.only else None
        budget = None if args.untimed else "default"
        picked = {"warm_start": args.warm_start, "N": args.horizon,
                  "coarsest_interval_s": args.coarsest_interval}  # fmt: skip
        controller = {k: v for k, v in picked.items() if v is not None}
        if args.replan_solver != "ipopt":
            controller["replan_solver"] = args.replan_solver
        if args.compile:
            controller["interior_compile"] = True
        if "N" in controller:  # a coarser start never coarsens below its own N
            fewest = ps.closed_loop_defaults().grid.fewest_intervals
            controller["fewest_intervals"] = min(fewest, controller["N"])
        res = run_conditions(args.random_goals, args.seed, args.out or CONDITIONS_FILE, conds,
                             budget, controller, args.replan_rate)  # fmt: skip
        print(res["table"])
        write_closed_loop_page(args, res, started)
    else:
        result = run(args.random_goals, args.replan_rate)
        print(json.dumps({k: v for k, v in result.items() if k not in ("scenarios", "random")}))
        write_closed_loop_page(args, result, started)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
