import importlib.util

import casadi as ca
import mujoco
import numpy as np
import pytest

from tasks.cartpole.estimation import (
    RunSpec,
    estimation_model,
    experiment,
    generate,
    make_estimator,
    monte_carlo,
    run,
)
from tasks.cartpole.problem import mass_matrix_rhs, wall_terms
from tasks.cartpole.walls_data import (
    ExcitationDesign,
    WallCartPoleParams,
    excite_model,
    tip_x,
)
from tasks.cartpole.walls_scene import (
    SCENE,
    compile_model,
    measure_wall_stiffness,
    simulate_mujoco,
    wall_force,
)
from toolkit.batch import run_parallel
from toolkit.errors import DataError, ProblemError, SolverOptionError
from toolkit.estimation import Estimator, Experiment, estimate, nrmse
from toolkit.problem import Problem

TRUE = WallCartPoleParams(mc=1.21, mp=0.33, k=140.0)


def _contact_data(params, seed=0, n=150, dt=0.02, scheme="implicit_euler", contacts=10):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        states, u, lam = excite_model(params, ExcitationDesign(), rng, n, dt, scheme)
        if (lam > 0).any(axis=1).sum() >= contacts:
            return states, u, lam
    raise AssertionError("no contact-rich excitation found")


def test_simulator_steps_satisfy_the_planner_equations_and_the_wall_complementarity():
    dt = 0.02
    states, u, lam = _contact_data(TRUE)
    par, walls = TRUE.task()
    q, v = ca.SX.sym("q", 2), ca.SX.sym("v", 2)
    qd, vd, us, ls = ca.SX.sym("qd", 2), ca.SX.sym("vd", 2), ca.SX.sym("u"), ca.SX.sym("l", 2)
    M, rhs = mass_matrix_rhs(q, v, us, par)
    gap, Q = wall_terms(q, ls, par, walls)
    f = ca.Function("f", [q, v, qd, vd, us, ls], [ca.vertcat(qd - v, M @ vd - rhs - Q), gap])
    worst, n_contact = 0.0, 0
    for k in range(len(u)):
        x0, x1 = states[k], states[k + 1]
        res, g = f(x1[:2], x1[2:], (x1[:2] - x0[:2]) / dt, (x1[2:] - x0[2:]) / dt, u[k], lam[k])
        worst = max(worst, float(np.max(np.abs(np.array(res)))))
        s = np.array(g).ravel() + lam[k] / walls.k
        assert np.all(lam[k] >= 0) and np.all(s >= -1e-12)
        assert np.max(np.abs(lam[k] * s)) < 1e-9
        n_contact += int(lam[k].max() > 0)
    assert worst < 1e-9
    assert n_contact >= 10


@pytest.mark.parametrize("scheme", ["implicit_euler", "midpoint"])
def test_noise_free_model_data_returns_the_true_parameters_to_1e_4(scheme):
    spec = RunSpec(seed=11, sigma=0.0, n_experiments=2, n_samples=101, scheme=scheme)
    out = run(spec)
    assert out["solved"], out["status"]
    for name, err in out["rel_error"].items():
        assert err < 1e-4, (name, out["true"][name], out["estimate"][name])
    assert out["nrmse"] < 1e-6


def test_noisy_data_fit_reaches_the_noise_floor_and_nearby_parameters():
    out = run(RunSpec(seed=5, sigma=1e-3, n_experiments=2, n_samples=101))
    assert out["solved"]
    assert 0.9 < out["nrmse"] / out["nrmse_noise_floor"] < 1.05
    assert max(out["rel_error"].values()) < 0.05


def test_each_experiment_gets_its_own_plan_and_residuals_match_the_data():
    states_a, u_a, _ = _contact_data(TRUE, seed=1, n=100, contacts=3)
    states_b, u_b, _ = _contact_data(TRUE, seed=2, n=100, contacts=3)
    rng = np.random.default_rng(0)
    exps = [
        experiment(states_a, u_a, 0.02, 0.0, rng, "a"),
        experiment(states_b, u_b, 0.02, 0.0, rng, "b"),
    ]
    res = estimate(estimation_model(), exps, observed=["q", "v[1]"])
    assert res.success
    assert [p.problem for p in res.plans] == ["cartpole_soft_walls[a]", "cartpole_soft_walls[b]"]
    for plan, st in zip(res.plans, (states_a, states_b), strict=True):
        assert np.max(np.abs(plan.x("q") - st[:, :2])) < 1e-4  # complementarity tol 1e-4
        assert plan.u("u").shape == (100, 1)
    assert res.residuals[0]["v[1]"].shape == (101, 1)
    assert set(res.nrmse_signals[1]) == {"q[0]", "q[1]", "v[1]"}


def test_nrmse_is_rms_error_over_range_per_signal():
    y = np.column_stack([np.linspace(0, 2, 5), np.linspace(-1, 1, 5)])
    m = y + np.array([[0.1, -0.2]])
    np.testing.assert_allclose(nrmse(y, m), [0.1 / 2, 0.2 / 2])


def _tiny_estimator():
    return make_estimator(1, 21, 0.02)


def test_wrong_shapes_nans_and_bad_time_stamps_raise_data_errors():
    est = _tiny_estimator()
    t = 0.02 * np.arange(21)
    good = {"q": np.random.default_rng(0).normal(size=(21, 2)), "v": np.ones((21, 2)) * [[1, 2]]}
    good["v"] = good["v"] + np.arange(21)[:, None]
    u = np.zeros((20, 1))
    with pytest.raises(DataError, match=r"'q' must be \(21, 2\)"):
        est.estimate([Experiment(t, {**good, "q": good["q"][:20]}, {"u": u})])
    bad = good["v"].copy()
    bad[3, 1] = np.nan
    with pytest.raises(DataError, match="NaN"):
        est.estimate([Experiment(t, {**good, "v": bad}, {"u": u})])
    with pytest.raises(DataError, match="NaN"):
        est.estimate([Experiment(t, good, {"u": np.full((20, 1), np.nan)})])
    with pytest.raises(DataError, match="input 'u' must be"):
        est.estimate([Experiment(t, good, {"u": np.zeros(21)})])
    with pytest.raises(DataError, match="no applied input"):
        est.estimate([Experiment(t, good, {})])
    with pytest.raises(DataError, match="not uniform"):
        est.estimate([Experiment(t**1.1, good, {"u": u})])
    with pytest.raises(DataError, match="expected 1 experiments"):
        est.estimate([Experiment(t, good, {"u": u})] * 2)
    with pytest.raises(DataError, match="constant"):
        est.estimate([Experiment(t, {**good, "q": np.zeros((21, 2))}, {"u": u})])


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
        Estimator(estimation_model(), 1, 11, 0.1, ["w"])


def test_monte_carlo_driver_is_deterministic_for_a_seed_whatever_the_backend():
    kw = dict(n_experiments=1, n_samples=41, progress=False)
    a = monte_carlo([1e-3], runs=2, seed=7, backend="serial", **kw)
    b = monte_carlo([1e-3], runs=2, seed=7, backend="process", workers=2, **kw)
    c = monte_carlo([1e-3], runs=2, seed=8, backend="serial", **kw)
    keep = ("seed", "true", "estimate", "nrmse", "status")
    assert [{k: r[k] for k in keep} for r in a] == [{k: r[k] for k in keep} for r in b]
    assert a[0]["true"] != a[1]["true"]  # different true parameters per run
    assert a[0]["true"] != c[0]["true"]


def test_ray_backend_without_ray_is_a_clear_error():
    if importlib.util.find_spec("ray") is not None:
        pytest.skip("ray is installed here; the error path cannot be exercised")
    with pytest.raises(SolverOptionError, match="needs Ray"):
        run_parallel(abs, [1, -2], backend="ray", progress=False)


def test_mjcf_wall_force_is_linear_in_penetration_with_the_planner_stiffness():
    for k in (30.0, 140.0, 600.0):
        _, model = compile_model(WallCartPoleParams(mc=0.8, mp=0.5, k=k))
        pens, forces, slope = measure_wall_stiffness(model)
        assert slope == pytest.approx(k, rel=2e-3)
        # MuJoCo's regulariser leaves an O(impedance) offset: 1e-4 * (unconstrained accel) / A0
        np.testing.assert_allclose(forces, k * pens, rtol=2e-3, atol=1e-3)
    data = mujoco.MjData(model)
    data.qpos[:] = [0.0, 0.3]  # tip at 0.177 m, inside the walls
    mujoco.mj_forward(model, data)
    assert data.ncon == 0 and wall_force(model, data) == 0.0


def test_mjcf_masses_and_lengths_come_from_the_parameters():
    p = WallCartPoleParams(mc=1.3, mp=0.27, k=80.0)
    _, model = compile_model(p)
    assert model.body("cart").mass[0] == pytest.approx(1.3)
    assert model.body("pole").mass[0] == pytest.approx(0.27)
    assert model.body("pole").ipos[2] == pytest.approx(-p.lc)
    data = mujoco.MjData(model)
    data.qpos[:] = [0.1, 0.4]
    mujoco.mj_forward(model, data)
    assert data.site("tip").xpos[0] == pytest.approx(float(tip_x(p, np.array([0.1, 0.4]))))
    spec, _ = compile_model(WallCartPoleParams())
    assert SCENE.read_text() == spec.to_xml()  # the committed scene is the generator's output


def test_mujoco_rollout_matches_the_midpoint_model_on_a_fine_grid_through_wall_contacts():
    dt = 0.002
    states, u, lam = _contact_data(TRUE, seed=3, n=600, dt=dt, scheme="midpoint", contacts=50)
    _, model = compile_model(TRUE)
    mj = simulate_mujoco(model, states[0], u, dt)
    assert (lam > 0).any(axis=1).sum() >= 50
    err = np.abs(mj - states).max(axis=0)
    scale = np.ptp(states, axis=0)
    assert np.all(err / scale < 2e-3), err / scale


def test_generated_experiments_hit_the_walls():
    true, _, data = generate(RunSpec(seed=4, sigma=0.0, source="mujoco", n_samples=101))
    for states, _ in data:
        assert np.sum(np.abs(tip_x(true, states[:, :2])) > true.d) >= 5


def test_a_subset_observed_from_a_short_block_array_raises_a_data_error():
    from tasks.cartpole.estimation import options

    est = Estimator(estimation_model(None, "implicit_euler", 0.02), 1, 21, 0.02,
                    ["q", "v[1]"], 1, options())  # fmt: skip
    t = 0.02 * np.arange(21)
    obs = {"q": np.zeros((21, 2)), "v": np.zeros((20, 2))}
    with pytest.raises(DataError, match=r"'v\[1\]' must be \(21, 1\), got \(20, 1\)"):
        est.estimate([Experiment(t, obs, {"u": np.zeros((20, 1))})])
