"""Parameter estimation for complementarity systems: measured trajectories in, parameters out.

The model is a one-phase :class:`~toolkit.problem.Problem` whose dynamics depend on bounded
parameters ``p``. Each experiment gets its own copy of the states, algebraic variables and
inputs (the problem's controls become per-experiment input signals, fixed to the applied
input), all copies share ``p``, and the experiments are solved as one NLP with the dynamics
and the complementarity constraints as constraints (relaxed and homotoped by
:mod:`toolkit.solve`). Initial states are free (estimated with ``p``) unless the model
declares an initial value (e.g. for an auxiliary state).

nRMSE (normalised root-mean-square error) of an experiment: for every observed scalar signal
``j`` (a state entry), ``RMSE_j = sqrt(mean_k (x_model_jk - y_jk)^2)`` over the K data
samples, divided by the range ``max_k y_jk - min_k y_jk`` of the observed signal; the
experiment's nRMSE is the mean over its signals. The NLP minimises the smooth surrogate
``sum_e mean_j RMSE_j^2 / range_j^2`` (the mean squared normalised error; its samples at
``t_1 .. t_K-1``, the implicit-Euler running-cost nodes).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from toolkit.complementarity import Homotopy, Pair
from toolkit.errors import DataError, ProblemError
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.solve import SolveOptions, Solver

_KEY = re.compile(r"^([A-Za-z_]\w*)(?:\[(\d+)\])?$")


@dataclass
class Experiment:
    """One experiment: time stamps, observed states and applied inputs.

    Attributes:
        t: Uniform time stamps (K,) [s].
        observed: Observed states: a state block name (all its entries, (K, n) or (K,)) or
            ``"name[i]"`` (one entry, (K,)) -> measured values at ``t``. Keys the estimator
            does not select are ignored; keys that are not model states are an error.
        inputs: Applied inputs: control block name -> (K-1, m) (or (K-1,)) values held on
            each interval ``[t_k, t_k+1]``.
        name: Label used in messages and plan names.
    """

    t: np.ndarray
    observed: dict[str, np.ndarray]
    inputs: dict[str, np.ndarray] = field(default_factory=dict)
    name: str = "experiment"


@dataclass
class EstimationResult:
    """Outcome of an estimation.

    Attributes:
        parameters: Estimated parameters, name -> (n,) array.
        nrmse: Per-experiment nRMSE (see the module docstring) [-].
        nrmse_signals: Per experiment, observed signal key -> nRMSE of that signal.
        residuals: Per experiment, observed key -> (K, n) observed minus model.
        plans: One Plan per experiment (states, algebraics, inputs under the model's names).
        plan: The Plan of the joint NLP.
        status: Solver status ("solved" or what went wrong).
    """

    parameters: dict[str, np.ndarray]
    nrmse: list[float]
    nrmse_signals: list[dict[str, float]]
    residuals: list[dict[str, np.ndarray]]
    plans: list[Plan]
    plan: Plan
    status: str

    @property
    def success(self) -> bool:
        """Whether the joint NLP solved (including the complementarity homotopy)."""
        return self.status == "solved"

    def value(self, name: str) -> float:
        """A scalar parameter's estimate."""
        return float(np.asarray(self.parameters[name]).reshape(-1)[0])


def nrmse(observed: np.ndarray, model: np.ndarray) -> np.ndarray:
    """Per-column nRMSE: RMS of ``model - observed`` over rows divided by the observed range.

    Args:
        observed: (K,) or (K, n) measured values.
        model: Same shape, model values.

    Returns:
        (n,) normalised RMS errors [-].

    Raises:
        DataError: on shape mismatch, non-finite values or a constant observed column.
    """
    y = _as_2d(observed, "observed")
    m = _as_2d(model, "model")
    if y.shape != m.shape:
        raise DataError(f"nrmse: observed {y.shape} and model {m.shape} differ in shape")
    span = np.ptp(y, axis=0)
    if np.any(span <= 0):
        raise DataError("nrmse: an observed signal is constant (zero range)")
    return np.sqrt(np.mean((m - y) ** 2, axis=0)) / span


def _as_2d(a, what: str) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise DataError(f"{what}: expected a (K,) or (K, n) array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DataError(f"{what}: contains NaN or inf")
    return arr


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
        self.keys = [self._parse_key(k) for k in observed]
        if not self.keys:
            raise ProblemError("no observed signal given")
        self.n_obs = sum(len(idx) for _, _, idx in self.keys)
        self.problem = self._build()
        opts = options or default_options()
        self.solver = Solver(self.problem, opts)

    # ------------------------------------------------------------------ building
    def _parse_key(self, key: str) -> tuple[str, str, list[int]]:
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
            y = self._check(ex)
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

    def _check(self, ex: Experiment) -> np.ndarray:
        """Validate one experiment; return the observed matrix (K, n_obs)."""
        t = np.asarray(ex.t, dtype=float)
        if t.ndim != 1 or t.size != self.K:
            raise DataError(f"experiment {ex.name!r}: t must be ({self.K},), got {t.shape}")
        if not np.all(np.isfinite(t)):
            raise DataError(f"experiment {ex.name!r}: time stamps contain NaN or inf")
        steps = np.diff(t)
        if np.any(np.abs(steps - self.dt) > 1e-9 * max(1.0, self.dt) + 1e-12):
            raise DataError(f"experiment {ex.name!r}: time stamps not uniform with dt={self.dt}")
        for key in set(ex.observed) - {k for k, _, _ in self.keys}:  # unselected: ignored
            try:
                self._parse_key(key)
            except ProblemError as exc:
                raise DataError(f"experiment {ex.name!r}: {exc}") from exc
        cols = []
        for key, blk, idx in self.keys:
            if key in ex.observed:
                a = np.asarray(ex.observed[key], dtype=float)
                a = a[:, None] if a.ndim == 1 else a
            elif blk in ex.observed and np.ndim(ex.observed[blk]) == 2:  # "v[1]" from "v"
                a = np.asarray(ex.observed[blk], dtype=float)
                if a.shape[1] != self.template.blocks[blk].size:
                    raise DataError(f"experiment {ex.name!r}: {blk!r} has {a.shape[1]} columns")
                a = a[:, idx]
            else:
                raise DataError(f"experiment {ex.name!r}: no data for observed key {key!r}")
            if a.shape != (self.K, len(idx)):
                raise DataError(
                    f"experiment {ex.name!r}: {key!r} must be ({self.K}, {len(idx)}), got {a.shape}"
                )
            if not np.all(np.isfinite(a)):
                raise DataError(f"experiment {ex.name!r}: {key!r} contains NaN or inf")
            cols.append(a)
        for n in self.template.names("control"):
            size = self.template.blocks[n].size
            if n not in ex.inputs:
                raise DataError(f"experiment {ex.name!r}: no applied input for control {n!r}")
            u = np.asarray(ex.inputs[n], dtype=float)
            if u.shape not in ((self.K - 1, size),) + (((self.K - 1,),) if size == 1 else ()):
                raise DataError(
                    f"experiment {ex.name!r}: input {n!r} must be ({self.K - 1}, {size}), got "
                    f"{u.shape}"
                )
            if not np.all(np.isfinite(u)):
                raise DataError(f"experiment {ex.name!r}: input {n!r} contains NaN or inf")
        extra = set(ex.inputs) - set(self.template.names("control"))
        if extra:
            raise DataError(f"experiment {ex.name!r}: inputs for unknown controls {sorted(extra)}")
        return np.hstack(cols)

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
