"""Solve a Problem with Ipopt through the complementarity homotopy; return a Plan."""

from __future__ import annotations

import hashlib
import time

import casadi as ca
import numpy as np

from toolkit.complementarity import residuals
from toolkit.errors import ProblemError, SolverError, SolverOptionError
from toolkit.guess import initial_point
from toolkit.homotopy import STEP_OK, Best, HomotopyRun
from toolkit.options import USABLE_LINEAR_SOLVERS, SolveOptions, ipopt_options, one_blas_thread
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.transcription import Transcription

__all__ = ["USABLE_LINEAR_SOLVERS", "SolveOptions", "Solver", "solve"]


class Solver:
    """A Problem transcribed and handed to Ipopt once; solve it many times (warm starts, MPC).

    Args:
        problem: the problem statement.
        options: solve options.
    """

    def __init__(self, problem: Problem, options: SolveOptions | None = None):
        if not isinstance(problem, Problem):
            raise ProblemError(f"expected a toolkit.Problem, got {type(problem).__name__}")
        self.options = options or SolveOptions()
        t0 = time.perf_counter()
        self.tr = Transcription(problem, self.options.reformulation)
        self.problem = problem
        self._solvers: dict[bool, ca.Function] = {}
        self.instance_options: dict[str, dict] = {}
        """The Ipopt options each instance was built with: "cold" and (if any) "warm"."""
        self._solver(warm=False)
        if self.options.warm_start_duals:
            self._solver(warm=True)  # built now, not inside the first (timed) warm solve
        self.build_time_s = time.perf_counter() - t0
        lay = self.tr.layout
        sig = repr([(k, s.rows, s.cols) for k, s in lay.segments.items()]) + repr(
            (self.tr.lbg.size, self.tr.n_p)
        )
        self.signature = hashlib.sha1(sig.encode()).hexdigest()[:16]

    def _solver(self, warm: bool) -> ca.Function:
        if warm in self._solvers:
            return self._solvers[warm]
        externals = any(ph.externals for ph in self.problem.phases)
        ip = ipopt_options(self.options, externals, self.tr.n_pairs > 0, warm)
        self.instance_options["warm" if warm else "cold"] = dict(ip)
        if not warm:
            self.ipopt_used = ip
        opts = {
            "ipopt": ip,
            "print_time": False,
            # casadi Callbacks (externals) cannot be expanded to SX
            "expand": self.options.expand and not externals,
            "error_on_fail": False,
        }
        one_blas_thread()
        try:
            solver = ca.nlpsol(f"{self.problem.name}_ipopt", "ipopt", self.tr.nlp, opts)
        except RuntimeError as exc:
            raise SolverOptionError(f"Ipopt rejected the options: {str(exc)[:300]}") from exc
        self._solvers[warm] = solver
        return solver

    # ------------------------------------------------------------------ solve
    def solve(
        self,
        guess=None,
        initial: dict | None = None,
        constants: dict | None = None,
        signals: dict | None = None,
        delta_start: float | None = None,
        time_budget_s: float | None = None,
        duals: tuple | None = None,
    ) -> Plan:
        """Solve through the δ homotopy and return a Plan (whatever happens).

        Args:
            guess: a previous Plan of the same problem structure (primal and dual warm start),
                or a dict ``{name: value or (K, n) trajectory}`` (per phase: ``{phase: {...}}``
                under the key "phases"), or None for the declared guesses.
            initial: per-state-block initial values overriding the declared ones.
            constants: values of constants overriding their defaults.
            signals: values of signals, (N+1, n) arrays (dict per phase if several phases).
            duals: (lam_x, lam_g) of a previous solve of this same Solver to warm start the
                multipliers with a guess dict (used with ``warm_start_duals``).
            time_budget_s: wall time [s] the homotopy may spend: no step starts that would
                end past it if it took as long as the step before (the plan then has status
                "time_limit" unless it already converged); combine with Ipopt's
                ``max_wall_time`` to bound a single step.
            delta_start: start the homotopy at this δ (skipping the larger ones), e.g. when
                the guess is an already complementary solution of a nearby problem (MPC).

        Returns:
            The Plan; ``plan.success`` tells whether it solved.
        """
        tr, opts = self.tr, self.options
        lbx, ubx = tr.bounds(initial)
        w0, lam_x, lam_g = initial_point(tr, self.signature, guess, duals)
        w0 = np.clip(w0, lbx, ubx)
        deltas = self._deltas(guess, delta_start)
        pv_base = tr.parameters(constants, signals)  # validated once, penalty set per step
        run = HomotopyRun(
            nlpsol=self._solver,
            step_data=lambda delta: self._step_data(delta, pv_base),
            residual=self._comp_residual,
            homotopy=opts.homotopy,
            pairs=tr.n_pairs > 0,
            exact=tr.reformulation == "penalty",
            warm_duals=opts.warm_start_duals,
            progress=opts.progress,
            ipopt_given=opts.ipopt,
        )
        run.run(w0, lam_x, lam_g, lbx, ubx, tr.lbg, deltas, time_budget_s)
        return self._finish(run, w0, deltas, pv_base, lbx, ubx)

    def _deltas(self, guess, delta_start: float | None) -> list[float]:
        """The δ schedule of a solve (one step without pairs; resumed for a warm plan)."""
        hom, pairs = self.options.homotopy, self.tr.n_pairs > 0
        deltas = hom.deltas() if pairs else [hom.delta_min]
        if delta_start is None and isinstance(guess, Plan) and guess.signature == self.signature:
            # resume the homotopy where the warm-start plan ended instead of relaxing it again
            delta_start = float(guess.stats.get("final_delta", hom.delta0))
        if pairs and delta_start is not None:
            if not delta_start > 0:
                raise SolverOptionError(f"delta_start must be positive, got {delta_start}")
            deltas = [d for d in deltas if d <= delta_start * (1 + 1e-9)] or [float(delta_start)]
        return deltas

    def _finish(self, run: HomotopyRun, w0, deltas, pv_base, lbx, ubx) -> Plan:
        """The Plan of a homotopy run: the best iterate, its status and the statistics."""
        tr, pairs = self.tr, self.tr.n_pairs > 0
        best = run.best
        if best is None:
            res = self._comp_residual(w0, self._step_data(deltas[-1], pv_base)[0])
            best = Best(w0, None, None, deltas[-1], res, float("nan"))
        res, fval = best.res, best.f
        pv = self._step_data(best.delta, pv_base)[0]
        stats = self._diagnostics(best.w, pv, lbx, ubx)
        status, audit = self._audit(run.status, stats, res)
        if np.isfinite(fval):
            fval = self.cost(fval, best.w, pv)
        t_total, t_eval = run.t_total, run.t_eval
        stats.update(
            objective=fval,
            iterations=run.iterations,
            homotopy_steps=len(run.log) if pairs else 0,
            homotopy_log=run.log,
            solve_time_s=t_total,
            eval_time_s=t_eval,
            other_time_s=max(t_total - t_eval, 0.0),
            eval_share=(t_eval / t_total) if t_total > 0 else 0.0,
            build_time_s=self.build_time_s,
            backtracks=run.backtracks,
            final_delta=best.delta,
            max_complementarity_product=res["max_abs_product"],
            max_complementarity_residual=res["residual"],
            max_complementarity_min=res["max_min"],
            ipopt_status=run.log[-1]["ipopt_status"] if run.log else None,
            ipopt_statuses=run.ipopt_statuses,
            audit=audit,
            n_pairs=tr.n_pairs,
            n_variables=tr.layout.size,
            n_constraints=int(tr.lbg.size),
            reformulation=tr.reformulation,
            ipopt_options={k: dict(v) for k, v in self.instance_options.items()},
        )
        return self._plan(best.w, best.lam_x, best.lam_g, status, stats, pv)

    def cost(self, f: float, w: np.ndarray, pv: np.ndarray) -> float:
        """The plan's reported cost: the NLP's objective f at w without the penalty's pair term.

        The pair term is zero at a complementary point; without it, costs of the penalty and
        the relaxed forms compare.
        """
        tr = self.tr
        if tr.reformulation == "penalty" and tr.n_pairs:
            a, b = tr.comp_fun(w, pv)
            f -= float(pv[tr.p_index["penalty"]] * np.sum(np.array(a) * np.array(b)))
        return f

    def point_plan(self, w, lam_x, lam_g, pv, lbx, ubx, step_status: str, stats: dict) -> Plan:
        """The audited Plan of a point another solver found for this NLP (e.g. a real-time one).

        The toolkit's audit (:meth:`_audit`) judges it like an Ipopt step: with
        ``step_status`` "solved" the plan is "solved" only when the point meets the
        feasibility and complementarity tolerances.

        Args:
            w: decision vector.
            lam_x: its bound multipliers (or None).
            lam_g: its constraint multipliers (or None).
            pv: the NLP parameters it was found for.
            lbx: lower variable bounds it was found for.
            ubx: upper variable bounds.
            step_status: the other solver's verdict ("solved" when it converged).
            stats: statistics to record (iterations, solve_time_s, ...), merged last.
        """
        w = np.asarray(w, dtype=float)
        res = self._comp_residual(w, pv)
        diag = self._diagnostics(w, pv, lbx, ubx)
        status, audit = self._audit(step_status, diag, res)
        diag.update(
            max_complementarity_product=res["max_abs_product"],
            max_complementarity_residual=res["residual"],
            max_complementarity_min=res["max_min"],
            audit=audit,
            n_pairs=self.tr.n_pairs,
            n_variables=self.tr.layout.size,
            n_constraints=int(self.tr.lbg.size),
            reformulation=self.tr.reformulation,
            build_time_s=self.build_time_s,
            **stats,
        )
        return self._plan(w, lam_x, lam_g, status, diag, pv)

    def _audit(self, run_status: str, stats: dict, res: dict) -> tuple[str, dict]:
        """The plan's status from the last step's and the toolkit's own audit.

        The audit recomputes, at the returned iterate, the dynamics defects and the bound,
        path and terminal constraint violations beyond Ipopt's relaxation of inequality
        bounds (``bound_relax_factor``·max(1, |bound|)), against Ipopt's ``constr_viol_tol`` as
        requested, the toolkit's or Ipopt's default 1e-4) and the complementarity stop test
        (against ``homotopy.tol``). A step Ipopt solved or solved to an acceptable level is
        "solved" only when the audit passes; otherwise it is "complementarity_not_reached",
        "acceptable" (Ipopt's acceptable level, audit failed) or "constraints_not_met".

        Returns:
            (status, audit dict with the tolerances, the checks and ``passed``).
        """
        feas_tol = float(self.ipopt_used.get("constr_viol_tol", 1e-4))
        comp_tol = self.options.homotopy.tol
        # bounds and inequalities beyond Ipopt's own relaxation of them (bound_relax_factor)
        feasible = max(stats["max_dynamics_defect"], stats.pop("_excess"))
        checks = {
            "feasibility": bool(feasible <= feas_tol),
            "complementarity": bool(self.tr.n_pairs == 0 or res["residual"] <= comp_tol),
        }
        passed = all(checks.values())
        status = run_status
        if run_status in STEP_OK:
            if passed:
                status = "solved"
            elif not checks["complementarity"]:
                status = "complementarity_not_reached"
            else:
                status = "acceptable" if run_status == "acceptable" else "constraints_not_met"
        audit = {
            "passed": passed,
            "feasibility_tol": feas_tol,
            "complementarity_tol": comp_tol,
            "checks": checks,
            "acceptable_passed_audit": run_status == "acceptable" and passed,
        }
        return status, audit

    def _step_data(self, delta: float, pv_base: np.ndarray):
        """NLP parameters and constraint upper bounds of one homotopy step at δ."""
        tr, hom = self.tr, self.options.homotopy
        pv = pv_base.copy()
        if tr.reformulation == "penalty":
            pv[tr.p_index["penalty"]] = hom.penalty_weight / delta
        ubg = tr.ubg.copy()
        for a, b in tr.groups.ranges.get("complementarity", []):
            ubg[a:b] = delta
        return pv, ubg

    def _comp_residual(self, w, pv) -> dict:
        if self.tr.n_pairs == 0:
            return residuals(np.zeros(0), np.zeros(0))
        a, b = self.tr.comp_fun(w, pv)
        return residuals(np.array(a), np.array(b))

    def _diagnostics(self, w, pv, lbx, ubx) -> dict:
        """Defects and violations at w; ``_excess``: violations beyond Ipopt's relaxed bounds."""
        tr = self.tr
        relax = float(self.ipopt_used.get("bound_relax_factor", 1e-8))
        g = np.array(tr.g_fun(w, pv)).ravel()
        dyn = np.concatenate([tr.groups.take(g, "dynamics"), tr.groups.take(g, "equations")])
        viol_g = excess_g = 0.0
        for grp in ("path", "terminal"):
            for a, b in tr.groups.ranges.get(grp, []):
                lo, hi = tr.lbg[a:b], tr.ubg[a:b]
                viol_g = max(viol_g, _violation(g[a:b], lo, hi, 0.0))
                excess_g = max(excess_g, _violation(g[a:b], lo, hi, relax))
        return {
            "max_dynamics_defect": float(np.max(np.abs(dyn), initial=0.0)),
            "max_bound_violation": _violation(w, lbx, ubx, 0.0),
            "max_constraint_violation": viol_g,
            "_excess": max(_violation(w, lbx, ubx, relax), excess_g),
        }

    def _plan(self, w, lam_x, lam_g, status, stats, pv) -> Plan:
        tr, pr, lay = self.tr, self.problem, self.tr.layout
        arrays, kinds = {}, {}
        for ph in pr.phases:
            for kind in ("state", "control", "algebraic"):
                for n in pr.names(kind, ph):
                    arrays[f"{ph.name}/{n}"] = lay.get(w, n, ph.name)
                    kinds[n] = kind
        for n in pr.names("parameter"):
            arrays[f"p/{n}"] = lay.get(w, n, pr.phases[0].name)
        return Plan(
            problem=pr.name,
            status=status,
            phases=[p.name for p in pr.phases],
            grid={p.name: p.N for p in pr.phases},
            durations=tr.durations(w, pv),
            kinds=kinds,
            arrays=arrays,
            stats=stats,
            restarts=sorted(lay.restarts),
            w=w,
            lam_x=lam_x,
            lam_g=lam_g,
            signature=self.signature,
        )


def solve(problem: Problem, options: SolveOptions | None = None, **kwargs) -> Plan:
    """Transcribe and solve a problem once (see :meth:`Solver.solve` for the keyword arguments)."""
    try:
        solver = Solver(problem, options)
    except RuntimeError as exc:  # casadi errors while building: report as a solver error
        raise SolverError(f"could not build the NLP of '{problem.name}': {exc}") from exc
    return solver.solve(**kwargs)


def _violation(x: np.ndarray, lo: np.ndarray, hi: np.ndarray, relax: float) -> float:
    """Largest violation of lo <= x <= hi, inequality bounds relaxed as Ipopt relaxes them.

    Bounds with lo < hi move out by ``relax``·max(1, |bound|); equalities stay exact.
    """
    ineq = lo < hi
    with np.errstate(invalid="ignore"):
        lo_r = np.where(ineq, lo - relax * np.maximum(1.0, np.abs(lo)), lo)
        hi_r = np.where(ineq, hi + relax * np.maximum(1.0, np.abs(hi)), hi)
    v = np.maximum(np.maximum(lo_r - x, x - hi_r), 0.0)
    return float(np.max(np.nan_to_num(v, nan=0.0), initial=0.0))
