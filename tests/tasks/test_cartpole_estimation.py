"""Estimation of cart mass, pole mass and wall stiffness of the soft-wall cart-pole from data."""

import importlib.util
import json

import casadi as ca
import mujoco
import numpy as np
import pytest

from tasks.cartpole.dynamics import mass_matrix_rhs, tip_x, wall_terms
from tasks.cartpole.estimation import (
    RunSpec,
    estimation_model,
    experiment,
    failed_run,
    generate,
    monte_carlo,
    run,
    run_safe,
)
from tasks.cartpole.walls_data import ExcitationDesign, excite_model, known_params
from tasks.cartpole.walls_scene import (
    SCENE,
    compile_model,
    measure_wall_stiffness,
    simulate_mujoco,
    wall_force,
)
from toolkit.estimation import estimate

TRUE = known_params(mc=1.21, mp=0.33, k=140.0)


def _contact_data(params, seed=0, n=150, dt=0.02, scheme="implicit_euler", contacts=10):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        states, u, lam = excite_model(params, ExcitationDesign(), rng, n, dt, scheme)
        if (lam > 0).any(axis=1).sum() >= contacts:
            return states, u, lam
    raise AssertionError("no contact-rich excitation found")


def test_the_known_constants_are_the_lcs_mjcf_values():
    p = known_params()
    got = (p.mc, p.mp, p.l, p.lc, p.inertia, p.d, p.k, p.g)
    assert got == (0.978, 0.411, 0.6, 0.4267, 0.0, 0.35, 100.0, 9.81)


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
    assert set(res.nrmse_signals[1]) == {"q[0]", "q[1]", "v[1]"}


def test_monte_carlo_driver_is_deterministic_for_a_seed_whatever_the_backend():
    kw = dict(n_experiments=1, n_samples=41, progress=False)
    a = monte_carlo([1e-3], runs=2, seed=7, backend="serial", **kw)
    b = monte_carlo([1e-3], runs=2, seed=7, backend="process", workers=2, **kw)
    c = monte_carlo([1e-3], runs=2, seed=8, backend="serial", **kw)
    keep = ("seed", "true", "estimate", "nrmse", "status")
    assert [{k: r[k] for k in keep} for r in a] == [{k: r[k] for k in keep} for r in b]
    assert a[0]["true"] != a[1]["true"]  # different true parameters per run
    assert a[0]["true"] != c[0]["true"]


def test_mjcf_wall_force_is_linear_in_penetration_with_the_planner_stiffness():
    for k in (30.0, 140.0, 600.0):
        model = compile_model(known_params(mc=0.8, mp=0.5, k=k))
        pens, forces, slope = measure_wall_stiffness(model)
        assert slope == pytest.approx(k, rel=2e-3)
        # MuJoCo's regulariser leaves an O(impedance) offset: 1e-4 * (unconstrained accel) / A0
        np.testing.assert_allclose(forces, k * pens, rtol=2e-3, atol=1e-3)
    data = mujoco.MjData(model)
    data.qpos[:] = [0.0, 0.3]  # tip at 0.177 m, inside the walls
    mujoco.mj_forward(model, data)
    assert data.ncon == 0 and wall_force(model, data) == 0.0


def test_compiled_masses_and_lengths_come_from_the_parameters():
    p = known_params(mc=1.3, mp=0.27, k=80.0, l=0.7, lc=0.5, d=0.4)
    model = compile_model(p)
    assert model.body("cart").mass[0] == pytest.approx(1.3)
    assert model.body("pole").mass[0] == pytest.approx(0.27)
    assert model.body("pole").ipos[2] == pytest.approx(-0.5)
    data = mujoco.MjData(model)
    data.qpos[:] = [0.1, 0.4]
    mujoco.mj_forward(model, data)
    assert data.site("tip").xpos[0] == pytest.approx(0.1 + 0.7 * np.sin(0.4))
    assert data.site("tip").xpos[0] == pytest.approx(float(tip_x(np.array([0.1, 0.4]), p)))
    r_tip = model.geom_size[model.geom("tip").id, 0]
    assert model.geom("wall_right").pos[0] - r_tip == pytest.approx(0.4)


def test_the_known_parameters_compile_to_the_shipped_mjcf():
    shipped = mujoco.MjModel.from_xml_path(str(SCENE))
    model = compile_model(known_params())
    for name in ("body_mass", "body_ipos", "body_inertia", "geom_pos", "site_pos", "pair_solimp"):
        np.testing.assert_array_equal(getattr(model, name), getattr(shipped, name), err_msg=name)
    np.testing.assert_allclose(model.pair_solref, shipped.pair_solref, rtol=1e-8)
    assert model.opt.timestep == shipped.opt.timestep


def test_mujoco_rollout_matches_the_midpoint_model_on_a_fine_grid_through_wall_contacts():
    dt = 0.002
    states, u, lam = _contact_data(TRUE, seed=3, n=600, dt=dt, scheme="midpoint", contacts=50)
    mj = simulate_mujoco(compile_model(TRUE), states[0], u, dt)
    assert (lam > 0).any(axis=1).sum() >= 50
    err = np.abs(mj - states).max(axis=0)
    scale = np.ptp(states, axis=0)
    assert np.all(err / scale < 2e-3), err / scale


def test_generated_experiments_hit_the_walls():
    true, _, data = generate(RunSpec(seed=4, sigma=0.0, source="mujoco", n_samples=101))
    for states, _ in data:
        assert np.sum(np.abs(tip_x(states[:, :2], true)) > true.d) >= 5


def test_the_runner_writes_the_results_fields_and_refuses_bad_settings(tmp_path, capsys):
    from tasks.cartpole.estimation_cli import main

    argv = ["--runs", "1", "--mujoco-runs", "1", "--sigmas", "1e-3", "--samples", "41",
            "--backend", "serial", "--no-plot", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0
    res = json.loads((tmp_path / "results.json").read_text())
    assert set(res) == {"settings", "by_sigma", "mujoco", "wall_time_s", "runs", "command",
                        "versions"}  # fmt: skip
    assert res["command"].startswith("estimate_params.py --runs 1 --mujoco-runs 1")
    assert res["settings"]["estimated"] == ["mc", "mp", "k"]
    assert [r["solved"] for r in res["runs"]["model"] + res["runs"]["mujoco"]] == [True, True]
    assert res["by_sigma"][0]["rel_error_median"]["mp"] < 0.05
    out = capsys.readouterr().out
    assert "model  σ=0.001   solved 1/1" in out and "mujoco σ=0.001   solved 1/1" in out
    assert main(["--runs", "0", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == "error: --runs must be >= 1 and --mujoco-runs >= 0"


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="no Ray")
def test_the_monte_carlo_on_ray_gives_the_runs_of_the_serial_backend():
    from toolkit.batch.ray_backend import start

    ray = start(workers=2)
    try:
        kw = dict(n_experiments=1, n_samples=41, progress=False)
        a = monte_carlo([1e-3], runs=2, seed=7, backend="serial", **kw)
        b = monte_carlo([1e-3], runs=2, seed=7, backend="ray", **kw)
    finally:
        ray.shutdown()
    keep = ("seed", "true", "status", "solved")
    assert [{k: r[k] for k in keep} for r in a] == [{k: r[k] for k in keep} for r in b]
    for ra, rb in zip(a, b, strict=True):
        for name in ("mc", "mp", "k"):
            assert rb["estimate"][name] == pytest.approx(ra["estimate"][name], rel=1e-8)
        assert rb["rel_error"]["mp"] < 0.1


def test_a_run_that_cannot_finish_is_an_unsolved_run_with_its_reason():
    spec = RunSpec(seed=1, sigma=1e-3)
    rec = failed_run(spec, "worker died: killed by SIGSEGV")
    assert rec["status"] == "error: worker died: killed by SIGSEGV" and not rec["solved"]
    assert (rec["seed"], rec["sigma"], rec["source"]) == (1, 1e-3, "model")
    bad = run_safe(RunSpec(seed=1, sigma=1e-3, source="nowhere"))
    assert bad["status"].startswith("error: unknown data source 'nowhere'")
    assert set(bad) == set(run(RunSpec(seed=1, sigma=0.0, n_experiments=1, n_samples=41)))


def test_the_runner_refuses_a_ray_address_without_the_ray_backend(tmp_path, capsys):
    from tasks.cartpole.estimation_cli import main

    assert main(["--ray-address", "127.0.0.1:6379", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == "error: --ray-address needs --backend ray"
