"""The estimation NLP: experiments sharing parameters, solved as one problem."""

from __future__ import annotations

import re

import casadi as ca
import numpy as np

from toolkit.complementarity import Homotopy, Pair
from toolkit.errors import DataError, ProblemError
from toolkit.estimation.data import (
    EstimationResult,
    Experiment,
    check_experiment,
    nrmse,
)
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.solve import SolveOptions, Solver

_KEY = re.compile(r"^([A-Za-z_]\w*)(?:\[(\d+)\])?$")


def default_options(tol: float = 1e-10, complementarity_tol: float = 1e-4) -> SolveOptions:
    """Solve options suited to estimation.

    Per-pair relaxation with δ = 1e-2, 1e-4, 1e-6, 1e-8 (warm-started, multipliers too, Ipopt's
    adaptive barrier update). The homotopy stops once ``max |min(a, b)|`` and ``max |a b|`` are
    below ``complementarity_tol``: a pair that touches (both sides ~0) leaves
    ``min(a, b) ~ sqrt(δ)`` and Ipopt does not enforce products below ~1e-10, so a tighter
    tolerance reports failures on fits that are converged; choose it below the noise of the data.

    Args:
        tol: Ipopt tolerance.
        complementarity_tol: Complementarity residual accepted (units of the pair's sides).
    """
    return SolveOptions(
        homotopy=Homotopy(delta0=1e-2, factor=0.01, delta_min=1e-8, tol=complementarity_tol),
        ipopt={"tol": tol, "max_iter": 3000, "mu_strategy": "adaptive"},
        warm_start_duals=True,
    )


class Estimator:
    """The estimation NLP of a model for a fixed experiment layout; build once, solve many.

    Args:
        problem: One-phase model with bounded parameters; its controls are the inputs. Its
            costs, terminal constraints and initial values are not used.
        n_experiments: Number of experiments (they share the time grid).
        n_samples: Time stamps K per experiment.
        dt: Sampling step [s].
        observed: Observed keys (``"q"``, ``"v[1]"``, ...), the same for every experiment.
        substeps: Model steps per sampling interval (the model grid is ``dt / substeps``).
        options: Solve options (homotopy, Ipopt); defaults suit estimation.

    Raises:
        ProblemError: if the model has no phase, several phases, unbounded parameters or
            an unknown observed key.
    """

    def __init__(
        self,
        problem: Problem,
        n_experiments: int,
        n_samples: int,
        dt: float,
        observed: list[str],
        substeps: int = 1,
        options: SolveOptions | None = None,
    ):
        _check_model(problem)
        if int(n_experiments) < 1 or int(n_samples) < 3 or int(substeps) < 1:
            raise DataError("need >= 1 experiment, >= 3 samples each and substeps >= 1")
        if not (np.isfinite(dt) and dt > 0):
            raise DataError(f"sampling step must be positive, got {dt}")
        self.template = problem
        self.E, self.K, self.M = int(n_experiments), int(n_samples), int(substeps)
        self.dt = float(dt)
        self.keys = [self.parse_key(k) for k in observed]
        if not self.keys:
            raise ProblemError("no observed signal given")
        self.n_obs = sum(len(idx) for _, _, idx in self.keys)
        self.problem = self._build()
        opts = options or default_options()
        self.solver = Solver(self.problem, opts)

    # ------------------------------------------------------------------ building
    def parse_key(self, key: str) -> tuple[str, str, list[int]]:
        """Split an observed key into (key, state block, entry indices).

        Raises:
            ProblemError: the key is not a state or ``state[i]`` of the model.
        """
        m = _KEY.match(str(key))
        blk = self.template.blocks.get(m.group(1)) if m else None
        if blk is None or blk.kind != "state":
            states = self.template.names("state")
            raise ProblemError(f"observed key {key!r} is not a state (or 'state[i]'): {states}")
        if m.group(2) is None:
            return key, blk.name, list(range(blk.size))
        i = int(m.group(2))
        if i >= blk.size:
            raise ProblemError(f"observed key {key!r}: '{blk.name}' has {blk.size} entries")
        return key, blk.name, [i]

    def _build(self) -> Problem:
        tpl = self.template
        tph = tpl.phases[0]
        new = Problem(f"{tpl.name}_estimation")
        shared_old, shared_new = [], []
        for n in tpl.names("constant"):
            b = tpl.blocks[n]
            shared_old.append(b.sym)
            shared_new.append(new.constant(n, b.size, b.value))
        for n in tpl.names("parameter"):
            b = tpl.blocks[n]
            shared_old.append(b.sym)
            shared_new.append(new.parameter(n, b.size, b.lb, b.ub, b.guess))
        N = self.M * (self.K - 1)
        ph = new.phase(tph.name, N=N, duration=self.dt * (self.K - 1), scheme=tph.scheme)
        for e in range(self.E):
            old, sub = [tpl.t, tph.T, *shared_old], [new.t, ph.T, *shared_new]
            rename = {}
            for n in tpl.names("state"):
                b = tpl.blocks[n]
                s = new.state(_tag(n, e), b.size, b.lb, b.ub, initial=b.initial)
                old += [b.sym, b.der]
                sub += [s, new.der(_tag(n, e))]  # by name: block_of(sym) fails on sizes
            for n in tpl.names("control"):
                b = tpl.blocks[n]
                old.append(b.sym)
                sub.append(new.signal(_tag(n, e), b.size))
            for n in tpl.names("algebraic", tph):
                b = tpl.blocks[n]
                rename[n] = _tag(n, e)
                decl = new.algebraic if b.phase is None else ph.algebraic
                old.append(b.sym)
                sub.append(decl(_tag(n, e), b.size, b.lb, b.ub))
            o, s = ca.vertcat(*old), ca.vertcat(*sub)

            def sub_e(expr, o=o, s=s):
                return ca.substitute(ca.SX(expr), o, s)

            for row in tph.dae_rows:
                ph.dae(sub_e(row))
            for eq in tph.equations:
                ph.equation(sub_e(eq))
            for expr, lo, hi in tph.constraints:
                ph.constraint(sub_e(expr), lo, hi)
            for p in tph.pairs:
                ph.pairs.append(
                    Pair(
                        rename[p.a],
                        p.ia,
                        p.side_a,
                        p.bound_a,
                        rename[p.b],
                        p.ib,
                        p.side_b,
                        p.bound_b,
                    )
                )
            y = new.signal(f"_obs_e{e}", self.n_obs)
            w = new.signal(f"_wobs_e{e}", self.n_obs)
            x = ca.vertcat(*[new.blocks[_tag(b, e)].sym[i] for _, b, idx in self.keys for i in idx])
            ph.running_cost(ca.dot(w, (x - y) ** 2))
        return new

    # ------------------------------------------------------------------ solving
    def estimate(
        self,
        experiments: list[Experiment],
        guess: list[dict] | None = None,
        parameter_guess: dict | None = None,
    ) -> EstimationResult:
        """Estimate the parameters from experiments laid out as declared.

        Args:
            experiments: ``n_experiments`` experiments with ``n_samples`` time stamps each.
            guess: Optional per-experiment dict of model-name -> trajectory guesses on the
                model grid (states (N+1, n), algebraics (N, n), N = substeps * (K - 1)).
                Observed states default to the data, interpolated.
            parameter_guess: Optional parameter name -> initial value.

        Returns:
            The EstimationResult.

        Raises:
            DataError: on wrong shapes, NaNs, non-uniform or mismatched time stamps.
        """
        if len(experiments) != self.E:
            raise DataError(f"expected {self.E} experiments, got {len(experiments)}")
        if guess is not None and len(guess) != self.E:
            raise DataError(f"guess: expected {self.E} dicts, got {len(guess)}")
        ph = self.problem.phases[0].name
        N = self.M * (self.K - 1)
        signals, per_phase, obs = {}, {}, []
        for e, ex in enumerate(experiments):
            y = check_experiment(self, ex)
            obs.append(y)
            span = np.ptp(y, axis=0)
            if np.any(span <= 0):
                raise DataError(f"experiment {ex.name!r}: an observed signal is constant")
            nodes = np.arange(N + 1) / self.M
            yfine = np.column_stack(
                [np.interp(nodes, np.arange(self.K), y[:, j]) for j in range(self.n_obs)]
            )
            wts = np.zeros((N + 1, self.n_obs))
            h = self.dt / self.M
            wts[self.M :: self.M] = 1.0 / (span**2 * self.n_obs * (self.K - 1) * h)
            signals[f"_obs_e{e}"] = yfine
            signals[f"_wobs_e{e}"] = wts
            for n in self.template.names("control"):
                u = np.asarray(ex.inputs[n], dtype=float)
                u = u.reshape(self.K - 1, -1)
                ufine = np.repeat(u, self.M, axis=0)
                signals[_tag(n, e)] = np.vstack([ufine[:1], ufine])
            g = per_phase
            col = 0
            for _key, b, idx in self.keys:
                if len(idx) == self.template.blocks[b].size:
                    g[_tag(b, e)] = yfine[:, col : col + len(idx)]
                col += len(idx)
            for n, val in (guess[e] if guess else {}).items():
                if n not in self.template.blocks:
                    raise ProblemError(f"guess for unknown variable {n!r}")
                g[_tag(n, e)] = val
        g0 = {"phases": {ph: per_phase}}
        for n, val in (parameter_guess or {}).items():
            g0[n] = val
        plan = self.solver.solve(guess=g0, signals=signals)
        return self._result(plan, experiments, obs)

    def _result(self, plan: Plan, experiments, obs) -> EstimationResult:
        tpl, ph = self.template, self.problem.phases[0].name
        params = {n: np.array(plan.p(n)) for n in tpl.names("parameter")}
        plans, scores, per_sig, resid = [], [], [], []
        for e, ex in enumerate(experiments):
            arrays = {f"p/{n}": v for n, v in params.items()}
            kinds = {}
            for kind in ("state", "algebraic"):
                for n in tpl.names(kind, tpl.phases[0]):
                    arrays[f"{ph}/{n}"] = plan.arrays[f"{ph}/{_tag(n, e)}"]
                    kinds[n] = kind
            for n in tpl.names("control"):
                u = np.asarray(ex.inputs[n], dtype=float).reshape(self.K - 1, -1)
                arrays[f"{ph}/{n}"] = np.repeat(u, self.M, axis=0)
                kinds[n] = "control"
            plans.append(
                Plan(
                    f"{tpl.name}[{ex.name}]",
                    plan.status,
                    [ph],
                    dict(plan.grid),
                    dict(plan.durations),
                    kinds,
                    arrays,
                    dict(plan.stats),
                )
            )
            col, sig, res = 0, {}, {}
            for key, b, idx in self.keys:
                model = arrays[f"{ph}/{b}"][:: self.M][:, idx]
                data = obs[e][:, col : col + len(idx)]
                res[key] = data - model
                for j, i in enumerate(idx):
                    sk = key if len(idx) == 1 else f"{b}[{i}]"
                    sig[sk] = float(nrmse(data[:, j], model[:, j])[0])
                col += len(idx)
            per_sig.append(sig)
            resid.append(res)
            scores.append(float(np.mean(list(sig.values()))))
        return EstimationResult(params, scores, per_sig, resid, plans, plan, plan.status)


def _tag(name: str, e: int) -> str:
    return f"{name}_e{e}"


def _check_model(problem: Problem) -> None:
    if not isinstance(problem, Problem):
        raise ProblemError(f"expected a toolkit Problem, got {type(problem).__name__}")
    if len(problem.phases) != 1:
        raise ProblemError(f"estimation needs a one-phase model, got {len(problem.phases)} phases")
    names = problem.names("parameter")
    if not names:
        raise ProblemError("the model has no parameter to estimate")
    for n in names:
        b = problem.blocks[n]
        if not (np.all(np.isfinite(b.lb)) and np.all(np.isfinite(b.ub))):
            raise ProblemError(f"parameter {n!r} needs finite lower and upper bounds")
    if problem.names("signal"):
        raise ProblemError(
            f"model signals {problem.names('signal')} are not supported: declare inputs as controls"
        )


def estimate(
    problem: Problem,
    experiments: list[Experiment],
    observed: list[str] | None = None,
    substeps: int = 1,
    options: SolveOptions | None = None,
    guess: list[dict] | None = None,
    parameter_guess: dict | None = None,
) -> EstimationResult:
    """Estimate a model's parameters from experiments (one joint NLP); see :class:`Estimator`.

    Args:
        problem: One-phase model with bounded parameters; controls are the applied inputs.
        experiments: Experiments on the same uniform time grid.
        observed: Observed keys (default: those of the first experiment).
        substeps: Model steps per sampling interval.
        options: Solve options.
        guess: Per-experiment trajectory guesses (see :meth:`Estimator.estimate`).
        parameter_guess: Initial parameter values by name.

    Returns:
        The EstimationResult.
    """
    if not experiments:
        raise DataError("no experiment given")
    t = np.asarray(experiments[0].t, dtype=float)
    if t.ndim != 1 or t.size < 3 or not np.all(np.isfinite(t)):
        raise DataError("experiment time stamps must be a finite 1-D array of >= 3 values")
    dt = float(t[1] - t[0])
    keys = list(observed if observed is not None else experiments[0].observed)
    est = Estimator(problem, len(experiments), t.size, dt, keys, substeps, options)
    return est.estimate(experiments, guess, parameter_guess)
