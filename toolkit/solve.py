"""Solve a Problem with Ipopt through the complementarity homotopy; return a Plan."""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from toolkit.complementarity import Homotopy, normalize_reformulation, residuals
from toolkit.errors import ProblemError, SolverError, SolverOptionError
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.transcription import Transcription

USABLE_LINEAR_SOLVERS = ("mumps", "spral")
_REFUSED = {
    "pardiso": "crashes the process (segmentation fault) in this casadi/Ipopt build",
    "pardisomkl": "is not built into this Ipopt",
    "ma27": "is not available (HSL is not shipped with casadi's wheel)",
    "ma57": "is not available (HSL is not shipped with casadi's wheel)",
    "ma77": "is not available (HSL is not shipped with casadi's wheel)",
    "ma86": "is not available (HSL is not shipped with casadi's wheel)",
    "ma97": "is not available (HSL is not shipped with casadi's wheel)",
    "wsmp": "is not built into this Ipopt",
}
_STATUS = {
    "Solve_Succeeded": "solved",
    "Solved_To_Acceptable_Level": "solved",
    "Infeasible_Problem_Detected": "infeasible",
    "Maximum_Iterations_Exceeded": "max_iterations",
    "Maximum_CpuTime_Exceeded": "time_limit",
    "Maximum_WallTime_Exceeded": "time_limit",
    "Restoration_Failed": "restoration_failed",
    "Search_Direction_Becomes_Too_Small": "step_too_small",
    "Diverging_Iterates": "diverging",
    "Invalid_Number_Detected": "invalid_number",
    "Error_In_Step_Computation": "step_error",
    "User_Requested_Stop": "stopped",
}
_EVAL_KEYS = (
    "t_wall_nlp_f",
    "t_wall_nlp_g",
    "t_wall_nlp_grad_f",
    "t_wall_nlp_jac_g",
    "t_wall_nlp_hess_l",
    "t_wall_nlp_grad",
)


@dataclass
class SolveOptions:
    """Options of a solve.

    Attributes:
        reformulation: complementarity relaxation: "per_pair" (2a, α·a·b <= δ for every pair),
            "per_step" (2b, Σ α·a·b <= δ per grid point) or "penalty" (cost += w/δ · Σ a·b).
        homotopy: δ schedule (see :class:`~toolkit.complementarity.Homotopy`).
        ipopt: Ipopt options passed through (e.g. {"max_iter": 500, "linear_solver": "spral"}).
        expand: expand the MX graph to SX for fast evaluation (recommended).
        warm_start_duals: warm start the multipliers too (a second Ipopt instance with
            ``warm_start_init_point``) when a previous solution is available.
        progress: callable receiving one dict per homotopy step (delta, status, iterations,
            residual, time_s), e.g. to print progress.
        verbose: print Ipopt's own output.
    """

    reformulation: str = "per_pair"
    homotopy: Homotopy = field(default_factory=Homotopy)
    ipopt: dict = field(default_factory=dict)
    expand: bool = True
    warm_start_duals: bool = False
    progress: Callable[[dict], None] | None = None
    verbose: bool = False

    def __post_init__(self):
        self.reformulation = normalize_reformulation(self.reformulation)
        if not isinstance(self.homotopy, Homotopy):
            raise SolverOptionError("homotopy must be a toolkit.Homotopy")
        if not isinstance(self.ipopt, dict):
            raise SolverOptionError("ipopt options must be a dict")
        ls = self.ipopt.get("linear_solver", "mumps")
        if str(ls).lower() in _REFUSED:
            raise SolverOptionError(
                f"Ipopt linear solver '{ls}' {_REFUSED[str(ls).lower()]}; "
                f"use one of {USABLE_LINEAR_SOLVERS}"
            )
        if str(ls).lower() not in USABLE_LINEAR_SOLVERS:
            raise SolverOptionError(
                f"unknown Ipopt linear solver '{ls}'; use one of {USABLE_LINEAR_SOLVERS}"
            )
        for key in self.ipopt:
            if not isinstance(key, str) or not key.replace("_", "").isalnum():
                raise SolverOptionError(f"malformed Ipopt option name {key!r}")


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
        ip = {
            "print_level": 5 if self.options.verbose else 0,
            "sb": "yes",
            "linear_solver": "mumps",
        }
        if not any(ph.externals for ph in self.problem.phases):
            # measured on the benchmark tasks: 1.2-4x fewer iterations than "monotone"; with
            # external functions (inexact Hessians, e.g. Coal callbacks) it can stall.
            ip["mu_strategy"] = "adaptive"
        if self.tr.n_pairs:
            # a·b <= δ with δ down to 1e-12 needs a tighter feasibility tolerance than
            # Ipopt's default (1e-4) or "solved" iterates violate the relaxation.
            ip["constr_viol_tol"] = 1e-10
        ip.update(self.options.ipopt)
        if warm:
            ip.setdefault("warm_start_init_point", "yes")
            ip.setdefault("warm_start_bound_push", 1e-6)
            ip.setdefault("warm_start_mult_bound_push", 1e-6)
            ip.setdefault("mu_init", 1e-4)
        opts = {
            "ipopt": ip,
            "print_time": False,
            # casadi Callbacks (externals) cannot be expanded to SX
            "expand": self.options.expand and not any(ph.externals for ph in self.problem.phases),
            "error_on_fail": False,
        }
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
            time_budget_s: stop the homotopy once this much wall time [s] is spent (the
                plan then has status "time_limit" unless it already converged); combine with
                Ipopt's ``max_wall_time`` to bound a single step.
            delta_start: start the homotopy at this δ (skipping the larger ones), e.g. when
                the guess is an already complementary solution of a nearby problem (MPC).

        Returns:
            The Plan; ``plan.success`` tells whether it solved.
        """
        tr, opts, hom = self.tr, self.options, self.options.homotopy
        lbx, ubx = tr.bounds(initial)
        w0, lam_x, lam_g = self._initial_point(guess)
        if duals is not None and lam_x is None:
            lx, lg = (np.asarray(d, dtype=float).ravel() for d in duals)
            if lx.size == tr.layout.size and lg.size == tr.lbg.size:
                lam_x, lam_g = lx, lg
        w0 = np.clip(w0, lbx, ubx)
        pairs = tr.n_pairs > 0
        deltas = hom.deltas() if pairs else [hom.delta_min]
        if delta_start is None and isinstance(guess, Plan) and guess.signature == self.signature:
            # resume the homotopy where the warm-start plan ended instead of relaxing it again
            delta_start = float(guess.stats.get("final_delta", hom.delta0))
        if pairs and delta_start is not None:
            if not delta_start > 0:
                raise SolverOptionError(f"delta_start must be positive, got {delta_start}")
            deltas = [d for d in deltas if d <= delta_start * (1 + 1e-9)] or [float(delta_start)]
        pv_base = tr.parameters(constants, signals)  # validated once, penalty set per step
        log, t_total, t_eval, iters = [], 0.0, 0.0, 0
        best = None  # (w, lam_x, lam_g, delta, res)
        last_ok_delta = None
        backtracks = 0
        queue = list(deltas)
        extension = hom.extension() if pairs else []
        final_status = "error: no solve"
        while queue:
            if time_budget_s is not None and t_total > time_budget_s:
                final_status = "time_limit"
                break
            delta = queue.pop(0)
            pv, ubg = self._step_data(delta, pv_base)
            warm = opts.warm_start_duals and lam_x is not None
            solver = self._solver(warm)
            args = {"x0": w0, "lbx": lbx, "ubx": ubx, "lbg": tr.lbg, "ubg": ubg, "p": pv}
            if warm:
                args.update(lam_x0=lam_x, lam_g0=lam_g)
            t0 = time.perf_counter()
            try:
                sol = solver(**args)
                st = solver.stats()
                raw_status = st.get("return_status", "unknown")
            except RuntimeError as exc:
                sol, st, raw_status = None, {}, f"error: {str(exc).splitlines()[0][:200]}"
            wall = time.perf_counter() - t0
            t_total += wall
            t_eval += sum(float(st.get(k, 0.0)) for k in _EVAL_KEYS)
            it = int(st.get("iter_count", 0))
            iters += it
            if raw_status == "Invalid_Option":
                raise SolverOptionError(f"Ipopt refused an option in {sorted(opts.ipopt)}")
            status = _STATUS.get(
                raw_status,
                raw_status if raw_status.startswith("error") else str(raw_status).lower(),
            )
            ok = sol is not None and status == "solved"
            entry = {"delta": delta, "status": status, "iterations": it, "time_s": wall}
            if sol is not None:
                w = np.array(sol["x"]).ravel()
                res = self._comp_residual(w, pv)
                entry.update(
                    residual=res["max_min"],
                    max_abs_product=res["max_abs_product"],
                    objective=float(sol["f"]),
                )
            log.append(entry)
            if opts.progress is not None:
                opts.progress(dict(entry, step=len(log), steps_planned=len(deltas)))
            if ok:
                w0 = w
                lam_x, lam_g = np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel()
                best = (w, lam_x, lam_g, delta, res, float(sol["f"]))
                last_ok_delta = delta
                final_status = "solved"
                converged = res["max_min"] <= hom.tol and res["max_abs_product"] <= hom.tol
                if pairs and hom.stop_early and converged:
                    break
                if pairs and not queue and not converged and extension:
                    queue.append(extension.pop(0))
                continue
            final_status = status
            if best is None and sol is not None:
                best = (
                    w,
                    np.array(sol["lam_x"]).ravel(),
                    np.array(sol["lam_g"]).ravel(),
                    delta,
                    res,
                    float(sol["f"]),
                )
            if last_ok_delta is not None and backtracks < hom.max_backtracks and pairs:
                backtracks += 1
                queue.insert(0, float(np.sqrt(last_ok_delta * delta)))
                continue
            break
        if best is None:
            w = w0
            res = self._comp_residual(w, self._step_data(deltas[-1], pv_base)[0])
            best = (w, None, None, deltas[-1], res, float("nan"))
        w, lx, lg, delta, res, fval = best
        if final_status == "solved" and pairs and res["max_min"] > hom.tol:
            final_status = "complementarity_not_reached"
        pv = self._step_data(delta, pv_base)[0]
        stats = self._diagnostics(w, pv, lbx, ubx)
        if tr.reformulation == "penalty" and tr.n_pairs and np.isfinite(fval):
            a, b = tr.comp_fun(w, pv)
            fval -= float(pv[tr.p_index["penalty"]] * np.sum(np.array(a) * np.array(b)))
        stats.update(
            objective=fval,
            iterations=iters,
            homotopy_steps=len(log) if pairs else 0,
            homotopy_log=log,
            solve_time_s=t_total,
            eval_time_s=t_eval,
            other_time_s=max(t_total - t_eval, 0.0),
            eval_share=(t_eval / t_total) if t_total > 0 else 0.0,
            build_time_s=self.build_time_s,
            backtracks=backtracks,
            final_delta=delta,
            max_complementarity_product=res["max_abs_product"],
            max_complementarity_residual=res["max_min"],
            n_pairs=tr.n_pairs,
            n_variables=tr.layout.size,
            n_constraints=int(tr.lbg.size),
            reformulation=tr.reformulation,
        )
        return self._plan(w, lx, lg, final_status, stats, pv)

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

    def _initial_point(self, guess):
        tr = self.tr
        if guess is None:
            return tr.default_guess(), None, None
        if isinstance(guess, Plan):
            if guess.signature == self.signature and guess.w is not None:
                return np.array(guess.w, dtype=float), guess.lam_x, guess.lam_g
            return self._guess_from_dict(_plan_to_dict(guess)), None, None
        if isinstance(guess, dict):
            return self._guess_from_dict(guess), None, None
        arr = np.asarray(guess, dtype=float)
        if arr.shape != (tr.layout.size,):
            raise ProblemError(f"guess vector: expected ({tr.layout.size},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ProblemError("guess vector contains NaN or inf")
        return arr.copy(), None, None

    def _guess_from_dict(self, guess: dict) -> np.ndarray:
        tr, lay = self.tr, self.tr.layout
        w = tr.default_guess()
        per_phase = guess.get("phases", {})
        for name, val in guess.items():
            if name in ("phases", "durations"):
                continue
            kind = lay.kind_of(name)
            if kind == "parameter":
                lay.set(w, name, val, lay.phases[0])
                continue
            phases = [p for p in lay.phases if lay.has(name, p)]
            arr = np.asarray(val, dtype=float)
            if arr.ndim == 2 and arr.shape[0] > 1 and len(phases) > 1:
                tot = sum(lay.grid[p] for p in phases)
                k = 0
                src = np.linspace(0, 1, arr.shape[0])
                for p in phases:
                    npts = lay.grid[p] + 1 if kind == "state" else lay.grid[p]
                    off = 0 if kind == "state" else 1
                    frac = (k + off + np.arange(npts)) / tot
                    lay.set(
                        w,
                        name,
                        np.column_stack(
                            [np.interp(frac, src, arr[:, j]) for j in range(arr.shape[1])]
                        ),
                        p,
                    )
                    k += lay.grid[p]
            else:
                for p in phases:
                    lay.set(w, name, arr, p)
        for p, vals in per_phase.items():
            for name, val in vals.items():
                lay.set(w, name, val, p)
        seg = lay.segment("", "T")
        for i, p in enumerate(lay.free_T):
            if p in guess.get("durations", {}):
                w[seg.offset + i] = float(guess["durations"][p])
        return w

    def _comp_residual(self, w, pv) -> dict:
        if self.tr.n_pairs == 0:
            return residuals(np.zeros(0), np.zeros(0))
        a, b = self.tr.comp_fun(w, pv)
        return residuals(np.array(a), np.array(b))

    def _diagnostics(self, w, pv, lbx, ubx) -> dict:
        tr = self.tr
        g = np.array(tr.g_fun(w, pv)).ravel()
        dyn = np.concatenate([tr.groups.take(g, "dynamics"), tr.groups.take(g, "equations")])
        viol_g = 0.0
        for grp in ("path", "terminal"):
            for a, b in tr.groups.ranges.get(grp, []):
                viol_g = max(
                    viol_g,
                    float(np.max(np.maximum(tr.lbg[a:b] - g[a:b], 0.0), initial=0.0)),
                    float(np.max(np.maximum(g[a:b] - tr.ubg[a:b], 0.0), initial=0.0)),
                )
        bound = np.maximum(np.maximum(lbx - w, w - ubx), 0.0)
        return {
            "max_dynamics_defect": float(np.max(np.abs(dyn), initial=0.0)),
            "max_bound_violation": float(np.max(bound, initial=0.0)),
            "max_constraint_violation": viol_g,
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


def _plan_to_dict(plan: Plan) -> dict:
    """Guess dict from a plan of another structure (trajectories resampled)."""
    out = {}
    for name, kind in plan.kinds.items():
        if name.startswith("_"):
            continue
        getter = {"state": plan.x, "control": plan.u, "algebraic": plan.y}[kind]
        try:
            out[name] = getter(name)
        except ProblemError:
            continue
    for key in plan.arrays:
        if key.startswith("p/"):
            out[key[2:]] = plan.arrays[key]
    return out


def solve(problem: Problem, options: SolveOptions | None = None, **kwargs) -> Plan:
    """Transcribe and solve a problem once (see :meth:`Solver.solve` for the keyword arguments)."""
    try:
        solver = Solver(problem, options)
    except RuntimeError as exc:  # casadi errors while building: report as a solver error
        raise SolverError(f"could not build the NLP of '{problem.name}': {exc}") from exc
    return solver.solve(**kwargs)
