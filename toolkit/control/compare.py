"""Side by side: the Ipopt re-plan and the real-time paths on the same recorded re-plan problems.

A :class:`~toolkit.control.mpc.RecedingHorizon` whose ``recorded`` is a list keeps every
timed re-plan's problem (its structure's key and the solve's arguments: warm start, measured
initial state, constants). :func:`replay_recorded` solves each of them again with the full
MPCC (Ipopt, the Solver the run used), with the real-time path (held mode, FATROP), the
interior-point path and any other Ipopt settings asked for (``variants``), from the same warm
start, and :func:`side_by_side`
summarises the CPU time, iterations, cost and constraint violation of each path, so a reader
sees what the speed costs.
"""

from __future__ import annotations

import time

import numpy as np

from toolkit.control.fallback import FallbackSolver
from toolkit.control.interior import Interior, InteriorError, InteriorSolver
from toolkit.control.mpc import RecedingHorizon
from toolkit.control.realtime import RealTime, RealTimeSolver
from toolkit.control.stagewise import StagewiseError
from toolkit.errors import ProblemError
from toolkit.options import SolveOptions
from toolkit.plan import Plan
from toolkit.solve import Solver

PATHS = ("ipopt", "realtime", "realtime_alone", "interior", "interior_alone")
"""The paths replayed: the full MPCC, the real-time path (with its fallback), its held-mode
solve alone (no fallback), the interior-point path (with its fallback) and its iterations alone
(no fallback)."""


def _row(path: str, plan: Plan, cpu: float) -> dict:
    st = plan.stats
    viol = max(st.get("max_dynamics_defect", np.nan), st.get("max_bound_violation", np.nan),
               st.get("max_constraint_violation", np.nan))  # fmt: skip
    return {
        "path": path,
        "status": plan.status,
        "solver": st.get("replan_solver", "ipopt"),
        "cpu_time_s": cpu,
        "iterations": int(st.get("iterations", 0)) + int(st.get("realtime_iterations", 0)),
        "objective": float(st.get("objective", np.nan)),
        "max_violation": float(viol),
        "max_complementarity": float(st.get("max_complementarity_residual", np.nan)),
    }


def replay_recorded(rh: RecedingHorizon, realtime: RealTime | None = None,
                    variants: dict[str, SolveOptions] | None = None,
                    interior: Interior | None = None) -> list[dict]:  # fmt: skip
    """Solve every recorded re-plan of ``rh`` with each path of :data:`PATHS` and ``variants``.

    Args:
        rh: a receding horizon that ran with ``recorded`` a list (and Ipopt re-plans).
        realtime: settings of the real-time path (None: ``RealTime()``).
        interior: settings of the interior-point path (None: ``Interior()``).
        variants: more paths: name -> solve options of an Ipopt Solver of the same problems
            (e.g. other Ipopt settings), solved after the paths of :data:`PATHS`.

    Returns:
        One dict per problem: ``index``, ``key`` (repr) and, per path, a dict of status,
        solver (which one produced the plan), cpu_time_s (``time.process_time``), iterations
        (the fast path's and Ipopt's), objective, max_violation (dynamics, bounds,
        constraints) and max_complementarity.

    Raises:
        ProblemError: nothing recorded, or a variant named like a path of :data:`PATHS`.
        StagewiseError: a recorded problem the real-time path cannot state.
        InteriorError: a recorded problem the interior-point path cannot take.
    """
    if not rh.recorded:
        raise ProblemError("no re-plan was recorded: set rh.recorded = [] before the run")
    variants = dict(variants or {})
    if clash := sorted(set(variants) & set(PATHS)):
        raise ProblemError(f"variant names {clash} are taken by the paths {list(PATHS)}")
    realtime, interior = realtime or RealTime(), interior or Interior()
    fast: dict = {}
    other: dict = {}
    rows = []
    for i, (key, kwargs) in enumerate(rh.recorded):
        base = rh.solvers[key]
        ipopt = base.full if isinstance(base, FallbackSolver) else base
        if key not in fast:
            fast[key] = (RealTimeSolver(ipopt.problem, ipopt.options, realtime),
                         InteriorSolver(ipopt.problem, ipopt.options, interior))  # fmt: skip
            for sv in fast[key]:
                sv.prepare(kwargs["initial"])  # built outside the timed solves
            other[key] = {n: Solver(ipopt.problem, o) for n, o in variants.items()}
        held, ipm = fast[key]
        held.skip = 0  # each problem on its own: the held mode is tried on every one
        row = {"index": i, "key": repr(key)}
        paths = [("ipopt", ipopt.solve), ("realtime", held.solve),
                 ("realtime_alone", _attempt(held)), ("interior", ipm.solve),
                 ("interior_alone", _attempt(ipm))]  # fmt: skip
        paths += [(n, sv.solve) for n, sv in other[key].items()]
        for path, solve in paths:
            cpu0 = time.process_time()
            plan = solve(**kwargs)
            row[path] = _row(path, plan, time.process_time() - cpu0)
        rows.append(row)
    return rows


def _attempt(solver: FallbackSolver):
    def attempt(guess=None, initial=None, constants=None, signals=None, delta_start=None,
                time_budget_s=None, duals=None) -> Plan:  # fmt: skip
        return solver.attempt(guess, initial, constants, signals, delta_start, duals)

    return attempt


def side_by_side(rows: list[dict]) -> list[dict]:
    """One summary per path of :func:`replay_recorded`'s rows (its variants included).

    Returns:
        Per path: problems, solved, by_realtime (plans a fast path produced: the held-mode
        solve or the interior-point iterations),
        cpu_p50_s / cpu_p95_s / cpu_max_s, iterations_median, cost_diff_median /
        cost_diff_max (|objective − Ipopt's| where both solved), max_violation and
        max_complementarity (over the solved plans).
    """
    out = []
    names = [k for k, v in rows[0].items() if isinstance(v, dict)] if rows else list(PATHS)
    for path in names:
        rs = [r[path] for r in rows]
        cpu = np.array([r["cpu_time_s"] for r in rs])
        ok = [(r[path], r["ipopt"]) for r in rows if r[path]["status"] == "solved"]
        both = [abs(a["objective"] - b["objective"]) for a, b in ok if b["status"] == "solved"]
        out.append({
            "path": path,
            "problems": len(rs),
            "solved": len(ok),
            "by_realtime": sum(r["solver"] != "ipopt" and r["status"] == "solved" for r in rs),
            "cpu_p50_s": float(np.percentile(cpu, 50)),
            "cpu_p95_s": float(np.percentile(cpu, 95)),
            "cpu_max_s": float(cpu.max()),
            "iterations_median": float(np.median([r["iterations"] for r in rs])),
            "cost_diff_median": float(np.median(both)) if both else float("nan"),
            "cost_diff_max": float(np.max(both)) if both else float("nan"),
            "max_violation": max((a["max_violation"] for a, _ in ok), default=float("nan")),
            "max_complementarity": max((a["max_complementarity"] for a, _ in ok),
                                       default=float("nan")),  # fmt: skip
        })  # fmt: skip
    return out


__all__ = ["PATHS", "InteriorError", "StagewiseError", "replay_recorded", "side_by_side"]
