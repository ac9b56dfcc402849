"""Estimating cart mass, pole mass and wall stiffness of the soft-wall cart-pole from data."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tasks.cartpole.dynamics import mass_matrix_rhs, tip_x, wall_terms
from tasks.cartpole.walls_data import (
    ESTIMATED,
    ExcitationDesign,
    WallCartPoleParams,
    excite_model,
    known_params,
)
from toolkit.batch import run_parallel, run_seeds
from toolkit.errors import DataError, ProblemError, ToolkitError
from toolkit.estimation import EstimationResult, Estimator, Experiment, default_options
from toolkit.problem import Problem
from toolkit.solve import SolveOptions

#: Bounds of the estimated parameters in the NLP (mc [kg], mp [kg], k [N/m]).
BOUNDS = {"mc": (0.1, 5.0), "mp": (0.05, 2.0), "k": (10.0, 1000.0)}
#: Range the Monte Carlo samples true parameters from (uniform).
TRUE_RANGE = {"mc": (0.7, 1.3), "mp": (0.25, 0.6), "k": (50.0, 200.0)}
#: Initial guesses of the estimator.
GUESS = {"mc": 1.0, "mp": 0.4, "k": 100.0}
OBSERVED = ["q", "v"]


def estimation_model(
    known: WallCartPoleParams | None = None,
    scheme: str = "implicit_euler",
    step: float | None = None,
) -> Problem:
    """The soft-wall cart-pole with mc, mp, k as parameters (the planner's equations).

    Uses ``tasks.cartpole.dynamics.mass_matrix_rhs`` and ``wall_terms`` with symbolic masses; the
    stiffness enters through ``s = gap + lam / k``, ``0 <= lam ⊥ s >= 0``. The NLP
    parameter is ``k_scaled = k / 100`` so that all three are of order one.

    With ``scheme="midpoint"`` the engine's implicit-Euler grid carries the implicit midpoint
    rule: an auxiliary state ``z`` is defined on each interval as the midpoint configuration
    ``z = q - (step/2) dq/dt`` (= (q_k + q_k+1)/2 on the grid), forces and the wall
    complementarity are evaluated at ``z`` and at the mean velocity ``v - (step/2) dv/dt``.
    Second order instead of first (used against MuJoCo data; see ``simulate_model``).

    Args:
        known: The constants treated as known (lengths, inertia, wall distance).
        scheme: "implicit_euler" (the planner's) or "midpoint".
        step: Model step [s] (required for "midpoint").

    Returns:
        A one-phase Problem (the phase length is set by the estimator).
    """
    known = known or known_params()
    par, walls = known.task(x_max=10.0)
    prob = Problem("cartpole_soft_walls")
    q = prob.state("q", 2, lb=[-2.0, -10.0], ub=[2.0, 10.0])
    v = prob.state("v", 2, lb=-50.0, ub=50.0)
    u = prob.control("u", 1)
    lam = prob.algebraic("lam", 2, lb=0.0, ub=np.inf)
    s = prob.algebraic("s", 2, lb=0.0, ub=np.inf)
    mc = prob.parameter("mc", 1, *BOUNDS["mc"], guess=GUESS["mc"])
    mp = prob.parameter("mp", 1, *BOUNDS["mp"], guess=GUESS["mp"])
    ks = prob.parameter(
        "k_scaled", 1, BOUNDS["k"][0] / 100, BOUNDS["k"][1] / 100, guess=GUESS["k"] / 100
    )
    ph = prob.phase("fit", N=1, duration=1.0)
    if scheme == "implicit_euler":
        zq, zv = q, v
        ph.ode(q, v)
    elif scheme == "midpoint":
        if step is None or not step > 0:
            raise ProblemError("the midpoint scheme needs the model step [s]")
        h = prob.constant("h", 1, value=step)
        zq = prob.state("z", 2, lb=[-2.0, -10.0], ub=[2.0, 10.0], initial=[0.0, 0.0])
        zv = v - 0.5 * h * prob.der(v)
        ph.dae(prob.der(q) - zv)
        ph.dae(zq - (q - 0.5 * h * prob.der(q)))
    else:
        raise ProblemError(f"unknown scheme {scheme!r}; use 'implicit_euler' or 'midpoint'")
    M, rhs = mass_matrix_rhs(zq, zv, u, par, mc=mc, mp=mp)
    gap, Q = wall_terms(zq, lam, par, walls)
    ph.dae(M @ prob.der(v) - rhs - Q)
    ph.equation(s - gap - lam / (100 * ks))
    ph.complementarity(("lam", "lower"), ("s", "lower"))
    return prob


def options(tol: float = 1e-10) -> SolveOptions:
    """Solve options: ``toolkit.estimation.default_options`` with complementarity tol 1e-4.

    The residual is in N (wall force) and m (spring length): below the smallest noise level.
    """
    return default_options(tol, complementarity_tol=1e-4)


def make_estimator(
    n_experiments: int,
    n_samples: int,
    dt: float,
    substeps: int = 1,
    scheme: str = "implicit_euler",
    known: WallCartPoleParams | None = None,
) -> Estimator:
    """Estimator of (mc, mp, k) for experiments observing the full state (q, v)."""
    model = estimation_model(known, scheme, dt / substeps)
    return Estimator(model, n_experiments, n_samples, dt, OBSERVED, substeps, options())


def sample_true(rng: np.random.Generator, base: WallCartPoleParams | None = None):
    """Draw true parameters uniformly from ``TRUE_RANGE`` (other constants from base)."""
    base = base or known_params()
    return base.replace(**{n: float(rng.uniform(*TRUE_RANGE[n])) for n in ESTIMATED})


def experiment(states: np.ndarray, u: np.ndarray, dt: float, sigma: float, rng, name="exp"):
    """An Experiment from states (K, 4) and inputs (K-1,), with Gaussian noise sigma added."""
    noisy = states + sigma * rng.standard_normal(states.shape)
    t = dt * np.arange(states.shape[0])
    return Experiment(t, {"q": noisy[:, :2], "v": noisy[:, 2:]}, {"u": u.reshape(-1, 1)}, name)


def contact_guess(exp: Experiment, known: WallCartPoleParams, substeps: int = 1) -> dict:
    """Guesses of the wall forces and spring lengths from the observed configurations."""
    q = np.asarray(exp.observed["q"], float)
    K = q.shape[0]
    nodes = np.arange(1, substeps * (K - 1) + 1) / substeps
    qf = np.column_stack([np.interp(nodes, np.arange(K), q[:, j]) for j in range(2)])
    tip = tip_x(qf, known)
    gap = np.column_stack([known.d - tip, known.d + tip])
    lam = GUESS["k"] * np.maximum(0.0, -gap)
    return {"lam": lam, "s": np.maximum(gap, 0.0) + 1e-3, "z": np.vstack([q[:1], qf])}


@dataclass(frozen=True)
class RunSpec:
    """One Monte Carlo run: seed, noise level, data source and experiment layout.

    Attributes:
        seed: Seed of this run's random generator (true parameters, inputs, noise).
        sigma: Noise standard deviation added to every observed state [m, rad, m/s, rad/s].
        source: "model" (implicit-Euler model, the estimator's own discretisation) or
            "mujoco" (MJCF simulated by MuJoCo).
        n_experiments: Experiments per run (sharing the parameters).
        n_samples: Samples per experiment.
        dt: Sampling step [s].
        substeps: Estimator model steps per sample (MuJoCo data: > 1 reduces the mismatch).
        scheme: Estimator discretisation, "implicit_euler" (the planner's; model data are
            simulated with it) or "midpoint".
    """

    seed: int
    sigma: float
    source: str = "model"
    n_experiments: int = 2
    n_samples: int = 151
    dt: float = 0.02
    substeps: int = 1
    scheme: str = "implicit_euler"


def generate(spec: RunSpec, design: ExcitationDesign | None = None, min_contacts: int = 5):
    """Draw true parameters and noise-free data for a run.

    Each experiment's input is re-drawn until the tip is past a wall at >= min_contacts
    samples (inputs that make the pole hit the walls).

    Returns:
        ``(true params, rng, [(states (K, 4), u (K-1,)), ...])``.
    """
    design = design or ExcitationDesign()
    rng = np.random.default_rng(spec.seed)
    true = sample_true(rng)
    model = None
    if spec.source == "mujoco":
        from tasks.cartpole.walls_scene import compile_model

        model = compile_model(true)
    elif spec.source != "model":
        raise DataError(f"unknown data source {spec.source!r}; use 'model' or 'mujoco'")
    data = []
    for _ in range(spec.n_experiments):
        for _attempt in range(50):
            if model is None:
                states, u, _ = excite_model(
                    true, design, rng, spec.n_samples - 1, spec.dt, spec.scheme
                )
            else:
                from tasks.cartpole.walls_scene import excite_mujoco

                states, u = excite_mujoco(model, design, rng, spec.n_samples - 1, spec.dt)
            pen = np.abs(tip_x(states[:, :2], true)) - true.d
            if np.sum(pen > 0) >= min_contacts:
                break
        data.append((states, u))
    return true, rng, data


_ESTIMATORS: dict = {}
SOURCES = ("model", "mujoco")


def run(spec: RunSpec) -> dict:
    """One Monte Carlo run: data, noise, estimation; a JSON-ready summary.

    Returns:
        Dict with the spec, true and estimated parameters, relative errors, per-experiment
        nRMSE, the noise-floor nRMSE (noisy vs noise-free data), status and timings.
    """
    true, rng, data = generate(spec)
    exps = [experiment(s, u, spec.dt, spec.sigma, rng, f"e{i}") for i, (s, u) in enumerate(data)]
    key = (spec.n_experiments, spec.n_samples, spec.dt, spec.substeps, spec.scheme)
    if key not in _ESTIMATORS:
        _ESTIMATORS[key] = make_estimator(*key)
    est = _ESTIMATORS[key]
    known = known_params()
    guess = [contact_guess(ex, known, spec.substeps) for ex in exps]
    if spec.scheme != "midpoint":
        guess = [{k: v for k, v in g.items() if k != "z"} for g in guess]
    res = est.estimate(exps, guess)
    return summarize(spec, true, res, exps, data)


def estimates(res: EstimationResult) -> dict[str, float]:
    """Estimated (mc, mp, k) in physical units."""
    return {"mc": res.value("mc"), "mp": res.value("mp"), "k": 100.0 * res.value("k_scaled")}


def summarize(spec: RunSpec, true: WallCartPoleParams, res: EstimationResult, exps, data):
    """JSON-ready summary of a run (see :func:`run`)."""
    from toolkit.estimation import nrmse

    est = estimates(res)
    tv = true.estimated()
    floor = []
    for ex, (states, _) in zip(exps, data, strict=True):
        noisy = np.hstack([ex.observed["q"], ex.observed["v"]])
        floor.append(float(np.mean(nrmse(noisy, states))))
    return {
        "seed": spec.seed,
        "sigma": spec.sigma,
        "source": spec.source,
        "status": res.status,
        "solved": res.success,
        "true": tv,
        "estimate": est,
        "rel_error": {n: abs(est[n] - tv[n]) / tv[n] for n in ESTIMATED},
        "nrmse": float(np.mean(res.nrmse)),
        "nrmse_noise_floor": float(np.mean(floor)),
        "iterations": int(res.plan.stats.get("iterations", 0)),
        "solve_time_s": float(res.plan.stats.get("solve_time_s", 0.0)),
    }


def failed_run(spec: RunSpec, error: str) -> dict:
    """The summary of a run that did not finish (an error, or its worker died): unsolved."""
    nan = {n: float("nan") for n in ESTIMATED}
    return {
        "seed": spec.seed, "sigma": spec.sigma, "source": spec.source,
        "status": f"error: {error}", "solved": False, "true": nan, "estimate": nan,
        "rel_error": nan, "nrmse": float("nan"), "nrmse_noise_floor": float("nan"),
        "iterations": 0, "solve_time_s": 0.0,
    }  # fmt: skip


def run_safe(spec: RunSpec) -> dict:
    """:func:`run`, with a failure (bad data, solver error) recorded as an unsolved run."""
    try:
        return run(spec)
    except ToolkitError as exc:
        return failed_run(spec, str(exc))


def monte_carlo(
    sigmas, runs: int, seed: int = 0, source: str = "model", backend: str = "process",
    workers: int | None = None, progress: bool = True, ray_address: str | None = None,
    **spec_kw,
) -> list[dict]:  # fmt: skip
    """Runs per noise level with seeds derived from ``(seed, source, level)``.

    Every run draws its own true parameters (``TRUE_RANGE``), input signals and noise, so
    the result is deterministic for a seed whatever the backend and the number of workers.

    Args:
        sigmas: Noise levels.
        runs: Runs per level.
        seed: Master seed.
        source: "model" or "mujoco".
        backend: "process", "serial" or "ray" (``toolkit.batch.run_parallel``: a run whose
            worker dies is recorded as an unsolved run with the reason, the others go on).
        workers: Parallel workers (processes, or CPUs of a local Ray instance).
        progress: Show a progress bar.
        ray_address: A running Ray cluster (None: a local instance on 127.0.0.1).
        **spec_kw: Further :class:`RunSpec` fields (n_experiments, n_samples, substeps, ...).

    Returns:
        The run summaries, level by level.
    """
    if source not in SOURCES:
        raise DataError(f"unknown data source {source!r}; use one of {SOURCES}")
    specs = [
        RunSpec(seed=s, sigma=float(sig), source=source, **spec_kw)
        for i, sig in enumerate(sigmas)
        for s in run_seeds([seed, SOURCES.index(source), i], runs)
    ]
    return run_parallel(run_safe, specs, backend, workers, progress, desc=f"{source} data",
                        on_failure=failed_run, ray_address=ray_address)  # fmt: skip
