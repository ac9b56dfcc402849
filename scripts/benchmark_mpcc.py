"""Benchmark section "mpcc": the hand-written MPCC floor, the defaults table, Ipopt's options.

- ``floor``: the soft-wall cart-pole (``tasks/cartpole`` soft_walls_lcs, N = 200) as a
  hand-written casadi NLP (implicit Euler, relaxation 2a, δ from 0.1 by ×0.1 to 1e-8, each
  step warm-started from the last, Ipopt at its defaults) against the toolkit's default
  solve of the same task, timed in the same run.
- ``table``: task × reformulation × δ schedule (δ0, factor) -> status, cost, iterations, time
  over the MPCC tasks, each built through the task contract and solved with the task's own
  options except the reformulation and the schedule; ``best`` per task; the cart-pole
  parameter estimation (one seeded run through its Estimator) is a row too. The markdown of
  the table is written to ``out/benchmark_mpcc_table.md``.
- ``ipopt``: the Ipopt options the toolkit sets itself (``mu_strategy``, ``constr_viol_tol``)
  against Ipopt's defaults, on the same tasks and the smooth cart-pole swing-ups.

Run alone with ``python scripts/benchmark_mpcc.py`` (it then also writes the page
docs/benchmarks/mpcc.md) or within ``scripts/benchmark.py``.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np

import tasks
from tasks.cartpole import estimation as est
from tasks.cartpole.dynamics import mass_matrix_rhs, wall_terms
from toolkit.estimation import Estimator
from toolkit.fileio import atomic_write_text, write_json
from toolkit.provenance import machine, markdown_table, write_page
from toolkit.solve import SolveOptions, Solver

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "benchmarks" / "mpcc.md"
REFORMULATIONS = ("per_pair", "per_step", "penalty")
#: (δ0, factor) columns: the previous default, the floor's, δ0 = 0.01 by ×0.1, the default.
SCHEDULES = ((1.0, 0.1), (0.1, 0.1), (0.01, 0.1), (0.01, 0.01))
FLOOR_DELTAS = tuple(10.0**-k for k in range(1, 9))  # 0.1 ... 1e-8


def _cartpole(key: str, N: int):
    mod = tasks.get("cartpole")
    sc = tasks.scenario(mod, key, N=N)
    return mod.build(sc, mod.load_model(sc)), mod.load_model(sc)


def mpcc_tasks():
    """(name, TaskProblem) of the MPCC tasks, built through the task contract."""
    for key in ("soft_walls_lcs", "soft_walls_light"):
        for N in (100, 200):
            yield f"cartpole_{key}_N{N}", _cartpole(key, N)[0]
    pend = tasks.get("pendulum")
    sc = pend.SCENARIOS["soft_walls"]
    yield "pendulum_soft_walls", pend.build(sc, pend.load_model(sc))
    push = tasks.get("pushing")
    for key, sc in push.SCENARIOS.items():
        yield f"pushing_{key}", push.build(sc, push.load_model(sc))
    reach = tasks.get("reach")
    sc = tasks.scenario(reach, "two_boxes", formulation="polytope")
    yield "reach_two_boxes_polytope", reach.build(sc, reach.load_model(sc))
    belt = tasks.get("belt_drive")
    sc = belt.SCENARIOS["nominal"]
    yield "belt_drive_nominal", belt.build(sc, belt.load_model(sc))


def task_names() -> list[str]:
    """Names of the table's rows (without building their problems)."""
    names = [
        f"cartpole_{k}_N{n}" for k in ("soft_walls_lcs", "soft_walls_light") for n in (100, 200)
    ]
    names += ["pendulum_soft_walls"] + [f"pushing_{k}" for k in tasks.get("pushing").SCENARIOS]
    return names + ["reach_two_boxes_polytope", "belt_drive_nominal", "cartpole_estimation"]


def solve_once(tp, options: SolveOptions) -> dict:
    """Build and solve a task problem once with options: status, cost, iterations, times."""
    t0 = time.perf_counter()
    solver = Solver(tp.problem, options)
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    kw = {"guess": tp.guess}
    if tp.signals is not None:
        kw["signals"] = tp.signals
    plan = solver.solve(**kw)
    return _row(plan.status, plan.stats, time.perf_counter() - t0, build_s)


def _row(status: str, st: dict, solve_s: float, build_s: float) -> dict:
    """One table row from a solve's status and statistics and its times [s]."""
    return {
        "status": status,
        "cost": st["objective"],
        "iterations": st["iterations"],
        "steps": st["homotopy_steps"],
        "solve_s": solve_s,
        "build_s": build_s,
        "residual": st["max_complementarity_residual"],
    }


def variant(tp, reformulation=None, delta0=None, factor=None, **ipopt) -> SolveOptions:
    """The task's own options with another reformulation, δ0, factor or Ipopt options."""
    return _variant(tp.solve_options, reformulation, delta0, factor, **ipopt)


def _variant(o: SolveOptions, reformulation=None, delta0=None, factor=None, **ipopt):
    hom = o.homotopy if delta0 is None else replace(o.homotopy, delta0=delta0)
    hom = hom if factor is None else replace(hom, factor=factor)
    if hom.delta_min > hom.delta0:
        hom = replace(hom, delta_min=hom.delta0)
    return replace(
        o,
        reformulation=reformulation or o.reformulation,
        homotopy=hom,
        ipopt={**o.ipopt, **ipopt},
        progress=None,
    )


def _key(ref: str, d0: float, f: float) -> str:
    return f"{ref}@{d0:g}x{f:g}"


def _own(o: SolveOptions) -> str:
    return _key(o.reformulation, o.homotopy.delta0, o.homotopy.factor)


def _fmt(r: dict) -> str:
    return (
        f"{r['status'][:14]:14s} J={r['cost']:10.5g} it={r['iterations']:5d} t={r['solve_s']:7.3f}s"
    )


def _rows(name: str, own: str, solve) -> dict:
    """Rows of one task: "task" (its own options), every reformulation × schedule, "best"."""
    rows = {"task": solve(None, None, None)}
    rows["task"]["options"] = own
    print(f"  {name:30s} {'task ' + own:24s} {_fmt(rows['task'])}", flush=True)
    for ref in REFORMULATIONS:
        for d0, f in SCHEDULES:
            key = _key(ref, d0, f)
            rows[key] = solve(ref, d0, f)
            print(f"  {name:30s} {key:24s} {_fmt(rows[key])}", flush=True)
    rows["best"] = best_key(rows)
    print(f"  {name:30s} best: {rows['best']}")
    return rows


def table_rows(names: list[str] | None = None) -> dict:
    """Rows per task (see :func:`_rows`), the estimation last."""
    out = {}
    for name, tp in mpcc_tasks():
        if names is None or name in names:
            out[name] = _rows(
                name,
                _own(tp.solve_options),
                lambda r, d, f, tp=tp: solve_once(tp, variant(tp, r, d, f)),
            )
    if names is None or "cartpole_estimation" in names:
        out["cartpole_estimation"] = _rows("cartpole_estimation", _own(est.options()), _estimate)
    return out


def _estimation_data(seed: int = 0, sigma: float = 1e-3):
    spec = est.RunSpec(seed=seed, sigma=sigma)
    true, rng, data = est.generate(spec)
    exps = [est.experiment(s, u, spec.dt, sigma, rng, f"e{i}") for i, (s, u) in enumerate(data)]
    guess = [est.contact_guess(ex, est.known_params(), spec.substeps) for ex in exps]
    return spec, exps, [{k: v for k, v in g.items() if k != "z"} for g in guess]


def _estimate(reformulation, delta0, factor) -> dict:
    """One estimation (seed 0, σ = 1e-3, model data) with the estimator's options varied."""
    spec, exps, guess = _estimation_data()
    options = _variant(est.options(), reformulation, delta0, factor)
    t0 = time.perf_counter()
    estimator = Estimator(
        est.estimation_model(), spec.n_experiments, spec.n_samples, spec.dt, est.OBSERVED,
        spec.substeps, options,
    )  # fmt: skip
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = estimator.estimate(exps, guess)
    row = _row(res.status, res.plan.stats, time.perf_counter() - t0, build_s)
    return {**row, "nrmse": float(np.mean(res.nrmse))}


def best_key(rows: dict, rel: float = 1e-3) -> str | None:
    """The solved row of least time among those within ``rel`` of the least solved cost."""
    ok = {
        k: r
        for k, r in rows.items()
        if k != "task" and isinstance(r, dict) and r["status"] == "solved"
    }
    if not ok:
        return None
    jmin = min(r["cost"] for r in ok.values())
    near = {k: r for k, r in ok.items() if r["cost"] <= jmin + rel * max(abs(jmin), 1e-9)}
    return min(near, key=lambda k: near[k]["solve_s"])


def markdown(table: dict) -> str:
    """The table as markdown: a row per task and reformulation, a column per δ schedule.

    Each cell is ``cost / iterations / time [s]`` (``-`` when the plan is not solved); the
    task's own options and the best cell (least time within 0.1% of the least cost) are named
    in the last columns.
    """
    head = "| task | reformulation | " + " | ".join(f"δ0 = {d:g}, ×{f:g}" for d, f in SCHEDULES)
    lines = [head + " | task's own | best |", "|" + "---|" * (len(SCHEDULES) + 4)]
    for name, rows in table.items():
        for i, ref in enumerate(REFORMULATIONS):
            cells = []
            for d0, f in SCHEDULES:
                cells.append(_cell(rows[_key(ref, d0, f)]))
            own = rows["task"]["options"] if i == 0 else ""
            best = (rows["best"] or "none") if i == 0 else ""
            lines.append(f"| {name if i == 0 else ''} | {ref} | " + " | ".join(cells)
                         + f" | {own} | {best} |")  # fmt: skip
    return "\n".join(lines)


# ----------------------------------------------------------------------------- the floor
def floor_nlp(N: int = 200):
    """The soft-wall cart-pole NLP written by hand: solver, bounds, initial point (δ in p)."""
    sc = tasks.get("cartpole").SCENARIOS["soft_walls_lcs"]
    model = tasks.get("cartpole").load_model(sc)
    par = replace(model.params, x_max=sc.x_max)
    walls, dt = model.walls, sc.dt
    X, Y, U = ca.SX.sym("X", 4, N + 1), ca.SX.sym("Y", 4, N), ca.SX.sym("U", 1, N)
    delta = ca.SX.sym("delta")
    dyn, eq, comp, J = [], [], [], 0
    for k in range(N):
        q1, v0, v1, lam, s = X[:2, k + 1], X[2:, k], X[2:, k + 1], Y[:2, k], Y[2:, k]
        M, rhs = mass_matrix_rhs(q1, v1, U[0, k], par)
        gap, Q = wall_terms(q1, lam, par, walls)
        dyn += [X[:2, k + 1] - X[:2, k] - dt * v1, M @ (v1 - v0) - dt * (rhs + Q)]
        eq.append(s - gap - lam / walls.k)
        comp.append(lam * s)  # 2a: λ_i s_i <= δ per pair
        J += dt * U[0, k] ** 2
    term = [X[:2, N] - ca.DM([0.0, np.pi]), X[2:, N]]
    g = ca.vertcat(*dyn, *eq, *comp, *term)
    n_eq, n_comp = 4 * N + 2 * N, 2 * N
    w = ca.vertcat(ca.vec(X), ca.vec(Y), ca.vec(U))
    nlp = {"x": w, "p": delta, "f": J, "g": g}
    solver = ca.nlpsol("mpcc_floor", "ipopt", nlp, {"ipopt": {"print_level": 0, "sb": "yes"},
                                                   "print_time": False})  # fmt: skip
    lbg = np.zeros(g.numel())
    ubg = np.zeros(g.numel())
    lbg[n_eq : n_eq + n_comp] = -np.inf
    ubg_comp = slice(n_eq, n_eq + n_comp)
    nX, nY = 4 * (N + 1), 4 * N
    lbx, ubx = np.full(w.numel(), -np.inf), np.full(w.numel(), np.inf)
    Xlo = np.tile([[-par.x_max], [-np.inf], [-np.inf], [-np.inf]], N + 1)
    Xlo[:, 0] = 0.0
    Xhi = -Xlo
    lbx[:nX], ubx[:nX] = Xlo.T.ravel(), Xhi.T.ravel()
    lbx[nX : nX + nY] = 0.0  # λ >= 0, s >= 0
    lbx[nX + nY :], ubx[nX + nY :] = -par.u_max, par.u_max
    x0 = np.zeros(w.numel())  # q from (0, 0) to (0, π), the rest 0 (the toolkit's guess)
    frac = np.linspace(0.0, 1.0, N + 1)
    x0[:nX] = np.column_stack([0 * frac, np.pi * frac, 0 * frac, 0 * frac]).ravel()
    return solver, {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}, x0, ubg_comp


def floor_solve(N: int = 200) -> dict:
    """Run the floor's homotopy (δ 0.1 -> 1e-8, primal warm starts): cost, iterations, time."""
    solver, args, x, comp = floor_nlp(N)
    its, t = 0, 0.0
    for d in FLOOR_DELTAS:
        ubg = args["ubg"].copy()
        ubg[comp] = d
        t0 = time.perf_counter()
        sol = solver(x0=x, p=d, **{**args, "ubg": ubg})
        t += time.perf_counter() - t0
        its += solver.stats()["iter_count"]
        status = solver.stats()["return_status"]
        x = np.array(sol["x"]).ravel()
        g = np.array(sol["g"]).ravel()
    return {"cost": float(sol["f"]), "iterations": its, "solve_s": t, "status": status,
            "max_product": float(np.max(g[comp]))}  # fmt: skip


def floor_row(N: int = 200, repeats: int = 3) -> dict:
    """The toolkit's default solve of soft_walls_lcs at N against the hand-written floor.

    The two alternate ``repeats`` times (the machine's load shared); each keeps its fastest.
    """
    tp, _ = _cartpole("soft_walls_lcs", N)
    fls, tks = [], []
    for _ in range(repeats):
        fls.append(floor_solve(N))
        tks.append(solve_once(tp, tp.solve_options))
    fl = min(fls, key=lambda r: r["solve_s"])
    tk = min(tks, key=lambda r: r["solve_s"])
    row = {
        "N": N,
        "floor": fl,
        "toolkit": tk,
        "toolkit_options": _own(tp.solve_options),
        "ratio": tk["solve_s"] / fl["solve_s"],
        "iteration_ratio": tk["iterations"] / fl["iterations"],
        "cost_ratio": tk["cost"] / fl["cost"],
    }
    print(
        f"  mpcc floor N={N}: toolkit {tk['solve_s']:.3f}s ({tk['iterations']} it, "
        f"J={tk['cost']:.5f}, {tk['status']}) vs hand-written {fl['solve_s']:.3f}s "
        f"({fl['iterations']} it, J={fl['cost']:.5f}): ratio {row['ratio']:.2f}, "
        f"cost ratio {row['cost_ratio']:.4f}"
    )
    return row


# ----------------------------------------------------------------------------- Ipopt options
#: Ipopt's own values of the options the toolkit sets (mu_strategy, constr_viol_tol).
IPOPT_DEFAULTS = {"mu_strategy": "monotone", "constr_viol_tol": 1e-4}
IPOPT_VARIANTS = {
    "toolkit": {},
    "mu_monotone": {"mu_strategy": "monotone"},
    "cvt_1e-4": {"constr_viol_tol": 1e-4},
    "ipopt_defaults": IPOPT_DEFAULTS,
}


def _swing_ups():
    mod = tasks.get("cartpole")
    for N in (100, 400, 1600):
        sc = tasks.scenario(mod, "swing_up", N=N, dt=3.3 / N)
        yield f"cartpole_swing_up_N{N}", mod.build(sc, mod.load_model(sc))


def ipopt_rows(names: list[str] | None = None) -> dict:
    """Rows per task and variant: the toolkit's Ipopt options against Ipopt's defaults.

    Tasks that state an option themselves keep it (the variant changes only the others).
    """
    out = {}
    for name, tp in [*_swing_ups(), *mpcc_tasks()]:
        if names is not None and name not in names:
            continue
        rows = {}
        for key, ip in IPOPT_VARIANTS.items():
            given = {k: v for k, v in ip.items() if k not in tp.solve_options.ipopt}
            rows[key] = solve_once(tp, variant(tp, **given))
            print(f"  {name:28s} {key:16s} {_fmt(rows[key])}")
        out[name] = rows
    return out


def run(names: list[str] | None = None, repeats: int = 3, ipopt: bool = True) -> dict:
    """The section: the floor, the defaults table, the Ipopt options (see the module doc)."""
    print(" floor:")
    floor = floor_row(200, repeats)
    print(" table (task x reformulation@delta0xfactor):")
    table = table_rows(names)
    md = markdown(table)
    print(md)
    out = {"floor": floor, "table": table, "table_markdown": md}
    if ipopt:
        print(" ipopt options:")
        out["ipopt"] = ipopt_rows(names)
    return out


# ----------------------------------------------------------------------------- the page
TABLE_NOTE = (
    "Cost / Ipopt iterations / solve time [s] per task, reformulation and δ schedule (δ0, "
    'factor per step); `-`: not solved; "task\'s own": the options the task solves with; '
    '"best": least time within 0.1 % of the least cost. Each task is built through the task '
    "contract and solved once per cell with its own options except the reformulation and the "
    "schedule; pushing min_time and mode_sequence as single solves, reach from its waypoint "
    "guess, the cart-pole estimation as one seeded run of its Estimator. Times are wall "
    "times of one solve on the machine of the header: rough on a shared machine. "
    "The defaults these figures chose are explained in [docs/homotopy.md](../homotopy.md)."
)


def _cell(r: dict) -> str:
    ok = r["status"] == "solved"
    return f"{r['cost']:.5g} / {r['iterations']} / {r['solve_s']:.2f}" if ok else "-"


def page_sections(result: dict) -> list[tuple[str, str]]:
    """The page: the floor, the defaults table, the Ipopt option rows (when run)."""
    f = result["floor"]
    floor = (
        f"Soft-wall cart-pole (soft_walls_lcs, N = {f['N']}), cost / iterations / time [s], "
        f"fastest of the alternating runs: the toolkit's default solve (`{f['toolkit_options']}`"
        f") {_cell(f['toolkit'])}; the same MPCC written by hand in casadi (implicit Euler, 2a, "
        f"δ from 0.1 by ×0.1 to 1e-8, primal warm starts, Ipopt's defaults) {_cell(f['floor'])}."
        f" Time ratio {f['ratio']:.2f}, iterations {f['iteration_ratio']:.2f}, cost "
        f"{f['cost_ratio']:.4f}."
    )
    sections = [("The hand-written MPCC floor", floor),
                ("Homotopy defaults: task × reformulation × δ schedule",
                 TABLE_NOTE + "\n\n" + result["table_markdown"])]  # fmt: skip
    if "ipopt" in result:
        rows = [(name, *map(_cell, by.values())) for name, by in result["ipopt"].items()]
        note = (f"Cost / iterations / solve time [s] with the toolkit's Ipopt options and with "
                f"Ipopt's own values of them ({IPOPT_DEFAULTS}); a task that sets an option "
                "itself keeps it.\n\n")  # fmt: skip
        sections.append(("Ipopt options", note + markdown_table(("task", *IPOPT_VARIANTS), rows)))
    return sections


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="*", default=None, help="table rows to run (default all)")
    ap.add_argument("--repeats", type=int, default=3, help="runs of the floor comparison")
    ap.add_argument("--no-ipopt", action="store_true", help="skip the Ipopt option rows")
    ap.add_argument("--out", default=str(ROOT / "out" / "benchmark_mpcc.json"))
    ap.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    args = ap.parse_args(argv)
    started = machine()
    if args.repeats < 1:
        print("error: --repeats must be >= 1", file=sys.stderr)
        return 2
    known = task_names() + [f"cartpole_swing_up_N{n}" for n in (100, 400, 1600)]  # ipopt rows
    unknown = sorted(set(args.tasks or ()) - set(known))
    if unknown:
        print(f"error: unknown --tasks {unknown}; choose from {known}", file=sys.stderr)
        return 2
    result = run(args.tasks, args.repeats, ipopt=not args.no_ipopt)
    out = write_json(args.out, result)
    md = atomic_write_text(
        Path(args.out).with_name("benchmark_mpcc_table.md"), result["table_markdown"] + "\n"
    )
    if not args.no_page:
        title = "MPCC: the hand-written floor, homotopy defaults, Ipopt options"
        write_page(args.page, title, argv, page_sections(result),
                   program="python scripts/benchmark_mpcc.py", started=started)  # fmt: skip
    print(f"wrote {out} and {md}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
