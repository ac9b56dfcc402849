"""The interior-point re-plan path: the task's own NLP, a few iterations per casadi call.

A warm-started re-plan converges in 10-20 interior-point iterations; Ipopt spends ~1.5 ms on
each at the pushing re-plan's size (its adaptive barrier update, MUMPS, per-call overhead),
where one sparse LDLᵀ of the KKT matrix takes ~0.04 ms (docs/realtime_replan.md). The
iterations (:mod:`toolkit.control.interior_point`) work on the same NLP as Ipopt gets.

A re-plan resumes its warm plan's homotopy step (δ) and takes the later steps Ipopt would, each
from the last, until the pairs meet the homotopy's tolerance. A step that does not converge is
tried once more from the same start with a larger initial barrier parameter
(``interior_retry_mu``): a warm start near the bounds is often too far off-centre for μ = 1e-4.

Without a line search it is a fast path only: its point is judged by the toolkit's audit
(:meth:`toolkit.solve.Solver.point_plan`), and a re-plan it does not solve goes to the full
MPCC (:class:`~toolkit.control.fallback.FallbackSolver`). Measured against Ipopt:
``scripts/benchmark_closed_loop.py --side-by-side``.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from toolkit.control.fallback import FallbackSolver
from toolkit.control.interior_point import Interior, InteriorError, InteriorPoint, InteriorResult
from toolkit.guess import initial_point
from toolkit.options import SolveOptions
from toolkit.plan import Plan
from toolkit.problem import Problem


class InteriorSolver(FallbackSolver):
    """A re-plan Solver whose first attempt is the interior-point path (module notes).

    A :class:`~toolkit.control.fallback.FallbackSolver`: its plans record ``replan_solver``
    ("interior" or, after a fallback, "ipopt").

    Args:
        problem: the problem statement.
        options: solve options of the full MPCC (the fallback).
        interior: settings of the path.

    Raises:
        InteriorError: a problem with external functions (the path expands the NLP to SX).
    """

    path = "interior"

    def __init__(self, problem: Problem, options: SolveOptions, interior: Interior | None = None):
        self.interior = interior or Interior()
        if any(ph.externals for ph in problem.phases):
            raise InteriorError(f"'{problem.name}' has external functions: the interior-point "
                                "path expands the NLP to SX and cannot take them")  # fmt: skip
        super().__init__(problem, options, self.interior.interior_fallback, 0)
        self._instances: dict[bytes, InteriorPoint] = {}
        nlp = self.tr.nlp
        self._f = ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]])

    def _instance(self, lbg, ubg, lbx, ubx) -> InteriorPoint:
        key = InteriorPoint.pattern(lbg, ubg, lbx, ubx)
        if key not in self._instances:
            feas = float(self.full.ipopt_used.get("constr_viol_tol", 1e-4))
            self._instances[key] = InteriorPoint(self.tr.nlp, lbg, ubg, lbx, ubx, self.interior,
                                                 feas)  # fmt: skip
        return self._instances[key]

    def prepare(self, initial: dict | None = None) -> None:
        """Build the iterations for the bounds ``initial`` gives (outside the timed re-plans).

        With ``interior_compile`` it waits until they are compiled.
        """
        lbx, ubx = self.tr.bounds(initial)
        delta = self.full._deltas(None, None)[0]
        _, ubg = self.full._step_data(delta, self.tr.parameters())
        self._instance(self.tr.lbg, ubg, lbx, ubx).wait_compiled()

    def attempt(self, guess=None, initial=None, constants=None, signals=None,
                delta_start=None, duals=None) -> Plan:  # fmt: skip
        """The interior-point path alone (no fallback): its audited Plan, solved or not.

        It takes the homotopy's steps as Ipopt would (one step for a re-plan that resumes its
        warm plan's δ), each from the last, and stops once the pairs meet the homotopy's
        tolerance; a step that does not converge is tried once more with
        ``interior_retry_mu``, and a second failure ends the attempt.
        """
        tr, full = self.tr, self.full
        lbx, ubx = tr.bounds(initial)
        w, lam_x, lam_g = initial_point(tr, self.signature, guess, duals)
        w = np.clip(w, lbx, ubx)
        base, tol = tr.parameters(constants, signals), full.options.homotopy.tol
        t0, its, retries, log = time.perf_counter(), 0, 0, []
        for delta in full._deltas(guess, delta_start):
            pv, ubg = full._step_data(delta, base)
            inst = self._instance(tr.lbg, ubg, lbx, ubx)
            res = inst.solve(w, lbx, ubx, pv, tr.lbg, ubg, lam_g, lam_x)
            if not res.converged and self.interior.interior_retry_mu is not None:
                retries, its = retries + 1, its + res.iterations
                res = inst.solve(w, lbx, ubx, pv, tr.lbg, ubg, lam_g, lam_x,
                                 self.interior.interior_retry_mu)  # fmt: skip
            its += res.iterations
            log.append({"delta": delta, "iterations": res.iterations,
                        "status": "solved" if res.converged else "not_converged"})  # fmt: skip
            w, lam_x, lam_g = res.w, res.lam_x, res.lam_g
            if not res.converged or not tr.n_pairs or full._comp_residual(w, pv)["residual"] <= tol:
                break
        wall = time.perf_counter() - t0
        stats = {"iterations": its, "homotopy_steps": len(log), "homotopy_log": log,
                 "solve_time_s": wall, "final_delta": delta, "replan_solver": self.path,
                 "realtime_status": _verdict(res), "interior_error": res.error,
                 "interior_saddle": res.saddle, "interior_retries": retries,
                 "interior_compiled": inst.native,
                 "ipopt_status": None}  # fmt: skip
        stats["objective"] = full.cost(float(self._f(w, pv)), w, pv)
        return full.point_plan(w, lam_x, lam_g, pv, lbx, ubx,
                               "solved" if res.converged else "not_converged", stats)  # fmt: skip


def _verdict(res: InteriorResult) -> str:
    """The attempt's verdict: "solved", "saddle point" (a KKT point, not a minimum) or not."""
    if res.converged:
        return "solved"
    return "saddle point" if res.saddle else "not converged"


__all__ = ["Interior", "InteriorError", "InteriorPoint", "InteriorResult", "InteriorSolver"]
