"""toolkit.estimation on a tiny inline complementarity model: a mass on a soft floor."""

import numpy as np
import pytest

from toolkit.errors import DataError, ProblemError
from toolkit.estimation import (
    EstimationResult,
    Estimator,
    Experiment,
    default_options,
    estimate,
    nrmse,
)
from toolkit.problem import Problem

DT, K = 0.02, 61
TRUE_M, TRUE_K = 0.7, 30.0  # [kg], [N/m]


def floor_model() -> Problem:
    """A point mass above a soft floor at x = 0: m v̇ = u + λ, 0 <= λ ⊥ x + λ/k >= 0."""
    prob = Problem("soft_floor")
    x = prob.state("x", 1, lb=-1.0, ub=1.0)
    v = prob.state("v", 1, lb=-10.0, ub=10.0)
    u = prob.control("u", 1)
    lam = prob.algebraic("lam", 1, lb=0.0, ub=np.inf)
    s = prob.algebraic("s", 1, lb=0.0, ub=np.inf)
    m = prob.parameter("m", 1, 0.1, 5.0, guess=1.0)
    k = prob.parameter("k", 1, 1.0, 100.0, guess=20.0)
    ph = prob.phase("fit", N=1, duration=1.0)
    ph.ode(x, v)
    ph.dae(m * prob.der(v) - u - lam)
    ph.equation(s - x - lam / k)
    ph.complementarity(("lam", "lower"), ("s", "lower"))
    return prob


def simulate(u: np.ndarray, x0=0.05, v0=0.0, m=TRUE_M, k=TRUE_K):
    """Implicit Euler with the floor's one-sided spring solved in closed form (per step)."""
    x, v = [x0], [v0]
    for uk in u:
        v1 = v[-1] + DT * uk / m  # free flight
        if x[-1] + DT * v1 < 0.0:  # in the floor: m (v1 - v0) = dt (u - k x1), x1 = x0 + dt v1
            v1 = (m * v[-1] + DT * uk - DT * k * x[-1]) / (m + DT**2 * k)
        x.append(x[-1] + DT * v1)
        v.append(v1)
    return np.array(x), np.array(v)


def experiment(phase: float, name: str, sigma: float = 0.0, seed: int = 0) -> Experiment:
    t = DT * np.arange(K)
    u = -3.0 + 4.0 * np.sin(4.0 * t[:-1] + phase)
    x, v = simulate(u)
    rng = np.random.default_rng(seed)
    x, v = x + sigma * rng.standard_normal(K), v + sigma * rng.standard_normal(K)
    return Experiment(t, {"x": x, "v": v[:, None]}, {"u": u.reshape(-1, 1)}, name)


def test_the_data_press_into_the_floor_for_a_part_of_the_experiment():
    ex = experiment(0.0, "a")
    inside = np.sum(ex.observed["x"] < 0)
    assert 10 <= inside <= K - 10


def test_noise_free_data_give_back_the_true_mass_and_stiffness():
    res = estimate(floor_model(), [experiment(0.0, "a"), experiment(1.0, "b")], observed=["x", "v"])
    assert isinstance(res, EstimationResult) and res.success, res.status
    assert res.value("m") == pytest.approx(TRUE_M, rel=1e-4)
    assert res.value("k") == pytest.approx(TRUE_K, rel=1e-3)
    assert max(res.nrmse) < 1e-4


def test_noisy_data_fit_down_to_the_noise_and_near_the_true_values():
    sigma = 1e-3
    exps = [experiment(0.0, "a", sigma, 1), experiment(1.0, "b", sigma, 2)]
    res = estimate(floor_model(), exps, observed=["x", "v"])
    assert res.success
    clean = [experiment(0.0, "a"), experiment(1.0, "b")]
    floor = [np.mean(nrmse(np.column_stack([n.observed["x"], n.observed["v"]]),
                           np.column_stack([c.observed["x"], c.observed["v"]])))
             for n, c in zip(exps, clean, strict=True)]  # fmt: skip
    assert np.mean(res.nrmse) < 1.05 * np.mean(floor)
    assert res.value("m") == pytest.approx(TRUE_M, rel=0.05)
    assert res.value("k") == pytest.approx(TRUE_K, rel=0.1)


def test_each_experiment_gets_its_own_plan_and_residuals_of_the_observed_subset():
    exps = [experiment(0.0, "a"), experiment(1.0, "b")]
    res = estimate(floor_model(), exps, observed=["x", "v[0]"])
    assert res.success
    assert [p.problem for p in res.plans] == ["soft_floor[a]", "soft_floor[b]"]
    for plan, ex in zip(res.plans, exps, strict=True):
        assert np.max(np.abs(plan.x("x")[:, 0] - ex.observed["x"])) < 1e-4
        assert plan.u("u").shape == (K - 1, 1)
    assert res.residuals[0]["v[0]"].shape == (K, 1)
    assert set(res.nrmse_signals[1]) == {"x", "v[0]"}


def test_substeps_refine_the_model_grid_and_still_fit_the_samples():
    est = Estimator(floor_model(), 1, K, DT, ["x", "v"], substeps=2, options=default_options())
    assert est.problem.phases[0].N == 2 * (K - 1)
    res = est.estimate([experiment(0.0, "a")])
    assert res.success
    assert res.plans[0].x("x").shape == (2 * (K - 1) + 1, 1)
    assert max(res.nrmse) < 0.02  # the half-step model differs from the data's full steps


def test_nrmse_is_the_rms_error_over_the_observed_range_per_signal():
    y = np.column_stack([np.linspace(0, 2, 5), np.linspace(-1, 1, 5)])
    m = y + np.array([[0.1, -0.2]])
    np.testing.assert_allclose(nrmse(y, m), [0.1 / 2, 0.2 / 2])
    with pytest.raises(DataError, match="constant"):
        nrmse(np.ones(4), np.ones(4))
    with pytest.raises(DataError, match="shape"):
        nrmse(np.ones(4), np.ones(5))


def test_wrong_shapes_nans_and_bad_time_stamps_raise_data_errors():
    est = Estimator(floor_model(), 1, 21, DT, ["x", "v"])
    t = DT * np.arange(21)
    rng = np.random.default_rng(0)
    good = {"x": rng.normal(size=21), "v": rng.normal(size=21)}
    u = np.zeros((20, 1))
    with pytest.raises(DataError, match=r"'x' must be \(21, 1\)"):
        est.estimate([Experiment(t, {**good, "x": good["x"][:20]}, {"u": u})])
    bad = good["v"].copy()
    bad[3] = np.nan
    with pytest.raises(DataError, match="NaN"):
        est.estimate([Experiment(t, {**good, "v": bad}, {"u": u})])
    with pytest.raises(DataError, match="NaN"):
        est.estimate([Experiment(t, good, {"u": np.full((20, 1), np.nan)})])
    with pytest.raises(DataError, match="input 'u' must be"):
        est.estimate([Experiment(t, good, {"u": np.zeros(21)})])
    with pytest.raises(DataError, match="no applied input"):
        est.estimate([Experiment(t, good, {})])
    with pytest.raises(DataError, match="unknown controls"):
        est.estimate([Experiment(t, good, {"u": u, "w": u})])
    with pytest.raises(DataError, match="not uniform"):
        est.estimate([Experiment(t**1.1, good, {"u": u})])
    with pytest.raises(DataError, match="expected 1 experiments"):
        est.estimate([Experiment(t, good, {"u": u})] * 2)
    with pytest.raises(DataError, match="constant"):
        est.estimate([Experiment(t, {**good, "x": np.zeros(21)}, {"u": u})])


def test_a_subset_observed_from_a_short_block_array_raises_a_data_error():
    est = Estimator(floor_model(), 1, 21, DT, ["x", "v[0]"])
    t = DT * np.arange(21)
    obs = {"x": np.linspace(0, 1, 21), "v": np.zeros((20, 1))}
    with pytest.raises(DataError, match=r"'v\[0\]' must be \(21, 1\), got \(20, 1\)"):
        est.estimate([Experiment(t, obs, {"u": np.zeros((20, 1))})])


def test_a_parameter_without_bounds_or_an_unknown_observed_state_is_a_problem_error():
    prob = Problem("free_mass")
    x = prob.state("x", 1)
    v = prob.state("v", 1)
    u = prob.control("u", 1)
    m = prob.parameter("m", 1, lb=0.1)  # no upper bound
    ph = prob.phase("fit", N=10, duration=1.0)
    ph.ode(x, v)
    ph.dae(m * prob.der(v) - u)
    with pytest.raises(ProblemError, match="parameter 'm' needs finite lower and upper bounds"):
        Estimator(prob, 1, 11, 0.1, ["x"])
    with pytest.raises(ProblemError, match="observed key 'w'"):
        Estimator(floor_model(), 1, 11, 0.1, ["w"])
    with pytest.raises(ProblemError, match="'x' has 1 entries"):
        Estimator(floor_model(), 1, 11, 0.1, ["x[3]"])
