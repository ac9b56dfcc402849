"""The real-time re-plan path: the contact mode held, FATROP on the stage-wise NLP, MPCC fallback.

A re-plan warm started from the previous solution mostly keeps its contact mode (which side
of every complementarity pair is at its bound). Holding that mode makes the re-plan a smooth
NLP without the bilinear pair penalty; stated stage by stage
(:class:`toolkit.control.stagewise.StageNLP`) it is solved by FATROP (shipped with casadi),
a Riccati-based interior-point method. When FATROP does not converge within
:attr:`RealTime.realtime_iterations`, or its point fails the toolkit's audit, the same re-plan is
solved as the full MPCC by the toolkit's Ipopt :class:`~toolkit.solve.Solver` (the mode
may then change). Measured against Ipopt: ``scripts/benchmark_closed_loop.py
--side-by-side``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.control.fallback import FallbackSolver
from toolkit.control.stagewise import StageNLP, StagewiseError, check_stagewise
from toolkit.errors import ProblemError
from toolkit.guess import initial_point
from toolkit.options import SolveOptions
from toolkit.plan import Plan
from toolkit.problem import Problem

REPLAN_SOLVERS = ("ipopt", "realtime", "interior")
"""How :class:`~toolkit.control.mpc.RecedingHorizon` solves a re-plan (``Replanning``): the full
MPCC through Ipopt, the held-mode FATROP path (this module) or the interior-point path
(:mod:`toolkit.control.interior`), each of the last two with the full MPCC as fallback."""


@dataclass(frozen=True)
class RealTime:
    """Settings of the real-time path (used with ``Replanning(replan_solver="realtime")``).

    Attributes:
        realtime_iterations: FATROP iterations before the re-plan falls back to the full MPCC.
        realtime_tol: FATROP's convergence tolerance [-].
        realtime_mu_init: FATROP's initial barrier parameter [-] (the warm start is near a
            solution).
        realtime_fallback: solve the full MPCC with Ipopt when the held-mode solve fails; without it
            the failed real-time plan is returned (and not followed).
        realtime_retry_after: after a held-mode solve of a structure failed, its next this
            many re-plans go to the full MPCC at once (0: always try the held mode first).
        realtime_mode_tol: a pair side at most this far from its bound counts as at it, and a
            held row's multiplier above this (relative to the largest) as pulling the held
            side off its bound: the mode must change [-].
    """

    realtime_iterations: int = 30
    realtime_tol: float = 1e-8
    realtime_mu_init: float = 1e-4
    realtime_fallback: bool = True
    realtime_retry_after: int = 5
    realtime_mode_tol: float = 1e-6

    def __post_init__(self) -> None:
        m = self.realtime_iterations
        if not (isinstance(m, int) and not isinstance(m, bool) and m >= 1):
            raise ProblemError(f"realtime_iterations must be an integer >= 1, got {m!r}")
        r = self.realtime_retry_after
        if not (isinstance(r, int) and not isinstance(r, bool) and r >= 0):
            raise ProblemError(f"realtime_retry_after must be an integer >= 0, got {r!r}")
        for name in ("realtime_tol", "realtime_mu_init", "realtime_mode_tol"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ProblemError(f"{name} must be a finite number > 0, got {v!r}")

    def fatrop(self) -> dict:
        """FATROP's own options."""
        return {
            "print_level": 0,
            "max_iter": int(self.realtime_iterations),
            "tol": float(self.realtime_tol),
            "mu_init": float(self.realtime_mu_init),
        }


def pair_sides(tr) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Variable index and sign of each side of every pair (side = sign·(w_i − bound)).

    Raises:
        StagewiseError: a side that is not one decision variable measured from a bound.
    """
    w, p = ca.MX.sym("w", tr.layout.size), ca.MX.sym("p", tr.n_p)
    a, b = tr.comp_fun(w, p)
    jac = ca.Function("pair_jac", [w, p], [ca.jacobian(a, w), ca.jacobian(b, w)])
    out = []
    for J in jac(np.zeros(tr.layout.size), np.zeros(tr.n_p)):
        J = np.array(ca.densify(J))
        nnz = np.count_nonzero(J, axis=1)
        idx = np.argmax(np.abs(J), axis=1)
        sign = J[np.arange(J.shape[0]), idx]
        if np.any(nnz != 1) or not np.all(np.isin(sign, (-1.0, 1.0))):
            raise StagewiseError(
                "the real-time path holds a contact mode by fixing one variable per pair: "
                f"'{tr.problem.name}' has pair sides that are not single variables at a bound"
            )
        out += [idx, sign]
    return out[0], out[1], out[2], out[3]


class RealTimeSolver(FallbackSolver):
    """A re-plan Solver holding the warm start's contact mode (see the module notes).

    A :class:`~toolkit.control.fallback.FallbackSolver`: its plans record ``replan_solver``
    ("realtime" or, after a fallback, "ipopt") and the real-time attempt in their stats.

    Args:
        problem: the problem statement.
        options: solve options of the full MPCC (the fallback).
        realtime: settings of the real-time path.

    Raises:
        StagewiseError: a problem the path cannot state (several phases, Radau, free
            durations, parameters, externals, pairs not on single variables).
    """

    path = "realtime"

    def __init__(self, problem: Problem, options: SolveOptions, realtime: RealTime | None = None):
        self.realtime = realtime or RealTime()
        super().__init__(problem, options, self.realtime.realtime_fallback,
                         self.realtime.realtime_retry_after)  # fmt: skip
        check_stagewise(self.tr)
        self.pairs = pair_sides(self.tr)
        self._nlps: dict[bytes, tuple[StageNLP, ca.Function]] = {}

    def _nlp(self, pattern: np.ndarray) -> tuple[StageNLP, ca.Function]:
        key = pattern.tobytes()
        if key not in self._nlps:
            sn = StageNLP(self.tr, pattern)
            opts = {"structure_detection": "manual", "N": sn.N, "nx": [sn.nx] * (sn.N + 1),
                    "nu": [sn.nu + sn.ny + sn.nx] * sn.N + [0], "ng": sn.ng,
                    "equality": [bool(v) for v in sn.lbg == sn.ubg], "expand": True,
                    "error_on_fail": False, "print_time": False,
                    "fatrop": self.realtime.fatrop()}  # fmt: skip
            self._nlps[key] = (sn, ca.nlpsol(f"{self.problem.name}_fatrop", "fatrop", sn.nlp, opts))
        return self._nlps[key]

    def prepare(self, initial: dict | None = None) -> None:
        """Build the stage-wise NLP for the initial-state entries ``initial`` fixes."""
        self._nlp(np.isfinite(self.tr.initial_state(initial)))

    def attempt(self, guess=None, initial=None, constants=None, signals=None,
                delta_start=None, duals=None) -> Plan:  # fmt: skip
        """The held-mode solve alone (no fallback): its audited Plan, solved or not.

        ``duals`` is accepted for the common interface and not used (FATROP starts its own).
        """
        tr, full = self.tr, self.full
        lbx, ubx = tr.bounds(initial)
        w0, _, _ = initial_point(tr, self.signature, guess)
        w0 = np.clip(w0, lbx, ubx)
        delta = full._deltas(guess, delta_start)[0]
        pv = full._step_data(delta, tr.parameters(constants, signals))[0]
        x_init = tr.initial_state(initial)
        pattern = np.isfinite(x_init)
        sn, fun = self._nlp(pattern)
        ia, sa, ib, sb = self.pairs
        a0, b0 = (np.array(v).ravel() for v in tr.comp_fun(w0, pv))
        mode = a0 <= b0  # side a held at its bound, else side b
        w0[ia[mode]] -= a0[mode] / sa[mode]
        w0[ib[~mode]] -= b0[~mode] / sb[~mode]
        pv0 = pv.copy()
        if tr.reformulation == "penalty":
            pv0[tr.p_index["penalty"]] = 0.0  # the held mode makes every pair term zero
        lo, hi = sn.bounds(lbx, ubx)
        held = sn.lift_of_orig[np.concatenate([ia[mode], ib[~mode]])]
        lo[held], hi[held] = -np.inf, np.inf  # the mode row fixes them (no duplicate bound)
        v0 = np.clip(sn.lift(w0), lo, hi)
        params = np.concatenate([pv0, x_init[pattern], mode.astype(float)])
        t1 = time.perf_counter()
        sol = fun(x0=v0, lbx=lo, ubx=hi, lbg=sn.lbg, ubg=sn.ubg, p=params)
        wall = time.perf_counter() - t1
        st = fun.stats()
        w = sn.unlift(np.array(sol["x"]).ravel())
        ok = bool(st.get("success", False))
        switch = self._mode_must_change(w, pv, mode, np.array(sol["lam_g"]).ravel(), sn)
        verdict = "mode must change" if ok and switch else ("solved" if ok else "not converged")
        ok = ok and not switch
        stats = {"objective": float(sol["f"]), "iterations": int(st.get("iter_count", 0)),
                 "homotopy_steps": 0, "homotopy_log": [], "solve_time_s": wall,
                 "final_delta": delta, "replan_solver": self.path, "realtime_status": verdict,
                 "realtime_mode_switches": int(switch), "ipopt_status": None}  # fmt: skip
        return full.point_plan(w, None, None, pv, lbx, ubx, "solved" if ok else "not_converged",
                               stats)  # fmt: skip

    def _mode_must_change(self, w, pv, mode, lam_g, sn: StageNLP) -> int:
        """Pairs whose held mode the solution would leave: biactive, the held side pulled up.

        At a pair with both sides at their bounds the MPCC lets the held side leave its bound
        without the other moving; when the held row's multiplier says the cost falls as it
        does (the multiplier of ``side = 0`` is positive: ∂f/∂side < 0), the held-mode
        solution is not a solution of the MPCC, and the re-plan goes to the full MPCC.
        """
        a, b = (np.array(v).ravel() for v in self.tr.comp_fun(w, pv))
        other = np.where(mode, b, a)
        lam = lam_g[sn.row_kind == "mode"]
        tol = self.realtime.realtime_mode_tol
        return int(np.sum((other <= tol) & (lam > tol * (1.0 + np.max(np.abs(lam), initial=0)))))


__all__ = ["REPLAN_SOLVERS", "RealTime", "RealTimeSolver", "StagewiseError", "pair_sides"]
