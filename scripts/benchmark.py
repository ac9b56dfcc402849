"""Benchmark of the toolkit (not a test): per-task solve figures, the hand-written floor, scaling.

Writes ``out/benchmark.json`` with ``tasks``, ``floor`` (swing-up, N = 100), ``floor_by_N``
(N = 100, 400, 1600 over 3.3 s), ``scaling`` and, where the other benchmark sections exist
(scripts/benchmark_*.py with a ``run() -> dict``), one key per section; ``mpcc`` holds the
MPCC floor (soft-wall cart-pole, N = 200), the task × reformulation × δ0 table and the Ipopt
option measurements (scripts/benchmark_mpcc.py).

Usage:
    python scripts/benchmark.py [--repeats 5] [--quick] [--sections rbd pushing ...]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import statistics
import time
from pathlib import Path

import casadi as ca
import numpy as np

import tasks
from tasks.cartpole.dynamics import mass_matrix_rhs
from toolkit.fileio import write_json
from toolkit.provenance import machine as machine_now
from toolkit.provenance import markdown_table, write_page
from toolkit.solve import Solver

ROOT = Path(__file__).resolve().parents[1]
#: Tasks whose scenarios are the benchmark systems (docs/model_and_physics.md#benchmark-systems);
#: rows ``<task>_<scenario>``.
SYSTEMS = ("pendulum", "acrobot", "cartpole")
IPOPT = {"print_level": 0, "sb": "yes", "linear_solver": "mumps", "mu_strategy": "adaptive"}
"""The toolkit's default Ipopt options, so that the floor solves the same NLP the same way."""
IPOPT_DEFAULTS = {"print_level": 0, "sb": "yes", "linear_solver": "mumps"}
"""Ipopt's own defaults (monotone mu): the floor as a casadi user writes it without tuning."""


def timed(fn, repeats: int):
    """Median wall time [s] of fn() over repeats, and the last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def cpu_timed(fn):
    """Wall and CPU time [s] of one call fn(), and its result."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0, out


def task_problems():
    """(name, TaskProblem) of every benchmark system, built through the task contract."""
    for task in SYSTEMS:
        mod = tasks.get(task)
        for key, sc in mod.SCENARIOS.items():
            yield f"{task}_{key}", mod.build(sc, mod.load_model(sc))


def cartpole_swing_up(N: int = 100, dt: float = 0.033):
    """The cart-pole swing-up scenario with N intervals of dt [s], and its model."""
    mod = tasks.get("cartpole")
    sc = tasks.scenario(mod, "swing_up", N=N, dt=dt)
    return sc, mod.load_model(sc)


def task_rows(repeats: int) -> list[dict]:
    """One row per task: sizes, iterations, build and solve time (medians)."""
    rows = []
    for name, tp in task_problems():
        build_s, solver = timed(lambda t=tp: Solver(t.problem, t.solve_options), repeats)
        solve_s, plan = timed(lambda s=solver, t=tp: s.solve(guess=t.guess), repeats)
        st = plan.stats
        rows.append(
            {
                "task": name,
                "N": sum(plan.grid.values()),
                "variables": st["n_variables"],
                "constraints": st["n_constraints"],
                "pairs": st["n_pairs"],
                "iterations": st["iterations"],
                "homotopy_steps": st["homotopy_steps"],
                "build_s": build_s,
                "solve_s": solve_s,
                "eval_share": st["eval_share"],
                "status": plan.status,
                "max_dynamics_defect": st["max_dynamics_defect"],
                "max_complementarity_residual": st["max_complementarity_residual"],
            }
        )
        print(
            f"  {name:28s} N={rows[-1]['N']:4d} it={st['iterations']:5d} "
            f"hom={st['homotopy_steps']:2d} build={build_s:.3f}s solve={solve_s:.3f}s "
            f"eval={st['eval_share']:.0%} {plan.status}"
        )
    return rows


def floor_solver(N: int = 100, dt: float = 0.033, ipopt: dict | None = None):
    """Hand-written casadi implicit-Euler cart-pole swing-up (the same NLP, no toolkit).

    Args:
        N: intervals.
        dt: interval [s].
        ipopt: Ipopt options (None: :data:`IPOPT`, the toolkit's own for this class).
    """
    par = cartpole_swing_up(N, dt)[1].params
    X = ca.SX.sym("X", 4, N + 1)
    U = ca.SX.sym("U", 1, N)
    g, J = [], 0
    for k in range(N):
        q1, v0, v1 = X[:2, k + 1], X[2:, k], X[2:, k + 1]
        M, rhs = mass_matrix_rhs(q1, v1, U[0, k], par)
        g.append(X[:2, k + 1] - X[:2, k] - dt * v1)
        g.append(M @ (v1 - v0) - dt * rhs)
        J += dt * U[0, k] ** 2
    w = ca.vertcat(ca.vec(X), ca.vec(U))
    nlp = {"x": w, "f": J, "g": ca.vertcat(*g)}
    solver = ca.nlpsol("floor", "ipopt", nlp, {"ipopt": ipopt or IPOPT, "print_time": False})
    lbx = np.full(w.numel(), -np.inf)
    ubx = np.full(w.numel(), np.inf)
    Xlo = np.tile([[-par.x_max], [-np.inf], [-np.inf], [-np.inf]], N + 1)
    Xhi = -Xlo
    Xlo[:, 0] = Xhi[:, 0] = 0.0
    Xlo[:, -1] = Xhi[:, -1] = [0.0, np.pi, 0.0, 0.0]
    lbx[: 4 * (N + 1)] = Xlo.T.ravel()
    ubx[: 4 * (N + 1)] = Xhi.T.ravel()
    lbx[4 * (N + 1) :] = -par.u_max
    ubx[4 * (N + 1) :] = par.u_max
    x0 = np.zeros(w.numel())
    frac = np.linspace(0, 1, N + 1)
    x0[: 4 * (N + 1)] = np.column_stack([0 * frac, np.pi * frac, 0 * frac, 0 * frac]).ravel()
    args = {"x0": x0, "lbx": lbx, "ubx": ubx, "lbg": 0, "ubg": 0}
    return solver, args


def floor_row(repeats: int, N: int = 100) -> dict:
    """Toolkit vs hand-written floor on the cart-pole swing-up over 3.3 s (wall and CPU times).

    Two floors: the same NLP with the toolkit's Ipopt options, and with Ipopt's own defaults.
    The three solves alternate (the machine's load is shared); each keeps its median times.
    """
    dt = 3.3 / N
    floors = {"floor": floor_solver(N, dt), "floor_defaults": floor_solver(N, dt, IPOPT_DEFAULTS)}
    sc, model = cartpole_swing_up(N, dt)
    tk = Solver(tasks.get("cartpole").build(sc, model).problem)
    wall: dict[str, list[float]] = {k: [] for k in ("toolkit", *floors)}
    cpu: dict[str, list[float]] = {k: [] for k in wall}
    sols = {}
    for _ in range(repeats):
        for name, (solver, args) in floors.items():
            t, c, sols[name] = cpu_timed(lambda s=solver, a=args: s(**a))
            wall[name].append(t)
            cpu[name].append(c)
        t, c, plan = cpu_timed(tk.solve)
        wall["toolkit"].append(t)
        cpu["toolkit"].append(c)
    med = {k: statistics.median(v) for k, v in wall.items()}
    mcpu = {k: statistics.median(v) for k, v in cpu.items()}
    row = {
        "N": N,
        "toolkit_s": med["toolkit"],
        "floor_s": med["floor"],
        "ratio": med["toolkit"] / med["floor"],
        "toolkit_iterations": plan.stats["iterations"],
        "floor_iterations": floors["floor"][0].stats()["iter_count"],
        "objective_toolkit": plan.stats["objective"],
        "objective_floor": float(sols["floor"]["f"]),
        "toolkit_cpu_s": mcpu["toolkit"],
        "floor_cpu_s": mcpu["floor"],
        "cpu_ratio": mcpu["toolkit"] / mcpu["floor"],
        "floor_defaults_s": med["floor_defaults"],
        "floor_defaults_cpu_s": mcpu["floor_defaults"],
        "floor_defaults_iterations": floors["floor_defaults"][0].stats()["iter_count"],
        "cpu_ratio_to_defaults": mcpu["toolkit"] / mcpu["floor_defaults"],
    }
    print(
        f"  floor N={N}: toolkit {med['toolkit']:.4f}s wall / {mcpu['toolkit']:.4f}s CPU "
        f"({row['toolkit_iterations']} it) vs hand-written {med['floor']:.4f}s / "
        f"{mcpu['floor']:.4f}s ({row['floor_iterations']} it), with Ipopt's defaults "
        f"{mcpu['floor_defaults']:.4f}s CPU ({row['floor_defaults_iterations']} it): CPU ratios "
        f"{row['cpu_ratio']:.2f} / {row['cpu_ratio_to_defaults']:.2f}"
    )
    return row


def _swing_up_problem(N: int, dt: float):
    sc, model = cartpole_swing_up(N, dt)
    return tasks.get("cartpole").build(sc, model).problem


def scaling_rows(repeats: int, sizes=(100, 200, 400, 800, 1600)) -> list[dict]:
    """Cart-pole swing-up at growing N (same duration 3.3 s): build and solve time."""
    rows = []
    for N in sizes:
        build_s, solver = timed(lambda n=N: Solver(_swing_up_problem(n, 3.3 / n)), repeats)
        solve_s, plan = timed(solver.solve, max(1, repeats // 2 if N > 400 else repeats))
        rows.append(
            {
                "N": N,
                "build_s": build_s,
                "solve_s": solve_s,
                "iterations": plan.stats["iterations"],
                "status": plan.status,
            }
        )
        print(
            f"  N={N:5d} build={build_s:.3f}s solve={solve_s:.3f}s "
            f"it={plan.stats['iterations']} {plan.status}"
        )
    t = {r["N"]: r["solve_s"] for r in rows}
    if 100 in t and 1600 in t:
        print(f"  time(1600)/time(100) = {t[1600] / t[100]:.1f}")
    return rows


def build_1000(repeats: int) -> float:
    """Build time [s] of a cart-pole N = 1000 problem (transcription + Ipopt instance)."""
    s, _ = timed(lambda: Solver(_swing_up_problem(1000, 0.0033)), repeats)
    print(f"  build N=1000: {s:.3f}s")
    return s


def extra_sections(names: list[str] | None) -> dict:
    """Run scripts/benchmark_<name>.py:run() for each section present (all when names None)."""
    out = {}
    for path in sorted((ROOT / "scripts").glob("benchmark_*.py")):
        name = path.stem[len("benchmark_") :]
        if names is not None and name not in names:
            continue
        spec = importlib.util.spec_from_file_location(f"benchmark_{name}", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        if not hasattr(mod, "run"):
            continue
        print(f"section {name}:")
        t0 = time.perf_counter()
        out[name] = mod.run()
        print(f"  ({time.perf_counter() - t0:.1f}s)")
    return out


PAGE = ROOT / "docs" / "benchmarks" / "benchmark.md"


def page_sections(result: dict) -> list[tuple[str, str]]:
    """The page: per-task solves, the hand-written floor by N, scaling, the other sections."""
    head = ("task", "N", "variables", "constraints", "pairs", "iterations", "homotopy steps",
            "build [s]", "solve [s]", "eval share", "status")  # fmt: skip
    rows = [(r["task"], r["N"], r["variables"], r["constraints"], r["pairs"], r["iterations"],
             r["homotopy_steps"], f"{r['build_s']:.3f}", f"{r['solve_s']:.3f}",
             f"{r['eval_share']:.0%}", r["status"]) for r in result["tasks"]]  # fmt: skip
    fhead = ("N", "toolkit wall / CPU [s]", "hand-written wall / CPU [s]", "CPU ratio",
             "iterations toolkit / hand-written", "Ipopt defaults CPU [s] (iterations)",
             "CPU ratio to defaults", "cost toolkit / hand-written")  # fmt: skip
    frows = [(r["N"], f"{r['toolkit_s']:.4f} / {r['toolkit_cpu_s']:.4f}",
              f"{r['floor_s']:.4f} / {r['floor_cpu_s']:.4f}", f"{r['cpu_ratio']:.2f}",
              f"{r['toolkit_iterations']} / {r['floor_iterations']}",
              f"{r['floor_defaults_cpu_s']:.4f} ({r['floor_defaults_iterations']})",
              f"{r['cpu_ratio_to_defaults']:.2f}",
              f"{r['objective_toolkit']:.6g} / {r['objective_floor']:.6g}")
             for r in result["floor_by_N"]]  # fmt: skip
    srows = [(r["N"], f"{r['build_s']:.3f}", f"{r['solve_s']:.3f}", r["iterations"], r["status"])
             for r in result["scaling"]]  # fmt: skip
    scaling = markdown_table(("N", "build [s]", "solve [s]", "iterations", "status"), srows)
    scaling += f"\n\nBuild time of the N = 1000 problem: {result['build_N1000_s']:.3f} s."
    own = {"machine", "tasks", "floor", "floor_by_N", "scaling", "build_N1000_s"}
    extra = sorted(k for k in result if k not in own)
    return [
        ("Benchmark systems (median build and solve times)", markdown_table(head, rows)),
        ("Cart-pole swing-up over 3.3 s: the toolkit against the same NLP written by hand",
         "The hand-written NLP solved with the toolkit's Ipopt options for its class, and with "
         "Ipopt's own defaults (`mu_strategy` monotone); CPU time is the process's, medians "
         "of alternating solves.\n\n" + markdown_table(fhead, frows)),
        ("Cart-pole swing-up at growing N (3.3 s)", scaling),
        ("Other sections", (f"Run here and kept in the JSON only: {', '.join(extra)}; each "
         "script's own run writes its page in this folder.") if extra
         else "None run here: each `scripts/benchmark_<name>.py` writes its own page."),
    ]  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs per timing (median)")
    ap.add_argument("--quick", action="store_true", help="repeats=1, no scaling beyond 400")
    ap.add_argument(
        "--sections",
        nargs="*",
        default=None,
        help="extra sections to run (default all scripts/benchmark_*.py)",
    )
    ap.add_argument("--out", default=str(ROOT / "out" / "benchmark.json"))
    ap.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    args = ap.parse_args(argv)
    started = machine_now()
    reps = 1 if args.quick else args.repeats
    machine = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "casadi": ca.__version__,
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    print(f"machine: {machine}")
    print("tasks:")
    result = {"machine": machine, "tasks": task_rows(reps)}
    print("floor:")
    result["floor"] = floor_row(max(reps, 3))
    result["floor_by_N"] = [result["floor"]] + [floor_row(max(reps, 3), n) for n in (400, 1600)]
    print("scaling:")
    sizes = (100, 200, 400) if args.quick else (100, 200, 400, 800, 1600)
    result["scaling"] = scaling_rows(reps, sizes)
    result["build_N1000_s"] = build_1000(reps)
    result.update(extra_sections(args.sections))
    out = write_json(args.out, result)
    if not args.no_page:
        title = "Toolkit: benchmark systems, the hand-written floor, scaling"
        write_page(args.page, title, argv, page_sections(result),
                   program="python scripts/benchmark.py", started=started)  # fmt: skip
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
