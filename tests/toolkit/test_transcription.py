"""Problem -> NLP: phases and switches, restarts, signals, external functions, residual rows."""

import casadi as ca
import numpy as np
import pytest

from toolkit.errors import ProblemError, ShapeError
from toolkit.problem import Problem
from toolkit.solve import solve


def test_two_phase_mode_sequence_with_free_durations_is_continuous_at_the_switch():
    prob = Problem("two_modes")
    x = prob.state("x", 1, initial=0.0)
    v = prob.state("v", 1, initial=0.0)
    u = prob.control("u", 1, lb=-1, ub=1)
    accel = prob.phase("accelerate", N=30, duration=(0.1, 5.0))
    accel.ode(x, v)
    accel.ode(v, u)
    accel.path(-u)  # u >= 0 in the first mode
    brake = prob.phase("brake", N=30, duration=(0.1, 5.0))
    brake.ode(x, v)
    brake.ode(v, u - 0.5 * v)  # a different (damped) mode
    brake.path(u)  # u <= 0 in the second mode
    prob.final_state(x, 1.0)
    prob.final_state(v, 0.0)
    prob.terminal_cost(accel.T + brake.T)
    plan = solve(prob)
    assert plan.success, plan.summary()
    for name in ("x", "v"):
        np.testing.assert_allclose(
            plan.x(name, "accelerate")[-1], plan.x(name, "brake")[0], atol=1e-12
        )
    d = plan.durations
    assert 0.1 <= d["accelerate"] <= 5.0 and 0.1 <= d["brake"] <= 5.0
    assert plan.u("u", "accelerate").min() >= -1e-8
    assert plan.u("u", "brake").max() <= 1e-8
    t = plan.t()
    assert t.size == 61 and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(t[-1], d["accelerate"] + d["brake"])


def test_signals_enter_the_cost_per_node():
    prob = Problem("track")
    x = prob.state("x", 1, initial=0.0)
    u = prob.control("u", 1)
    ref = prob.signal("ref", 1)
    ph = prob.phase("run", N=50, duration=1.0)
    ph.ode(x, u)
    ph.running_cost(1e4 * (x - ref) ** 2 + 1e-4 * u**2)
    t = np.linspace(0, 1, 51)
    plan = solve(prob, signals={"ref": np.sin(3 * t)[:, None]})
    assert plan.success
    assert np.abs(plan.x("x")[5:, 0] - np.sin(3 * t[5:])).max() < 0.02


def test_external_functions_such_as_coal_distances_constrain_every_node():
    from toolkit.geometry import shapes
    from toolkit.geometry.distance import SignedDistanceCallback

    cb = SignedDistanceCallback(shapes.cylinder(0.05, 1.0), shapes.box([0.2, 0.2, 1.0]), name="d")
    xy = ca.MX.sym("xy", 2)
    pose_disk = ca.vertcat(xy, 0, ca.vec(ca.DM.eye(3)))
    pose_box = ca.vertcat(0.5, 0.0, 0.0, ca.vec(ca.DM.eye(3)))
    dist = ca.Function("dist", [xy], [cb(ca.vertcat(pose_disk, pose_box))])
    prob = Problem("disk_past_box")
    p = prob.state("p", 2, initial=[0.0, 0.01])
    v = prob.state("v", 2, initial=[0.0, 0.0])
    u = prob.control("u", 2, lb=-5, ub=5)
    ph = prob.phase("go", N=30, duration=2.0)
    ph.ode(p, v)
    ph.ode(v, u)
    ph.running_cost(ca.sumsqr(u))
    ph.external(dist, [p], 0.0, np.inf)
    prob.final_state(p, [1.0, 0.0])
    prob.final_state(v, [0.0, 0.0])
    plan = solve(prob)
    assert plan.success, plan.summary()
    d = np.array([float(dist(q)) for q in plan.x("p")[1:]])
    assert d.min() >= -1e-7
    assert d.min() <= 1e-4  # the obstacle is in the way: the constraint is active
    with pytest.raises(ShapeError, match="arg 0"):
        ph.external(dist, [v[0]], 0.0, np.inf)


def test_phases_that_restart_act_as_independent_experiments_sharing_parameters():
    # two "experiments" of a decaying state x' = -k x with different lengths and initial
    # values; the shared rate k is estimated from both
    k_true = 0.7
    prob = Problem("two_experiments")
    x = prob.state("x", 1, initial=1.0)
    k = prob.parameter("k", 1, lb=0.01, ub=5.0, guess=2.0)
    experiments = (("e1", 20, 2.0, 1.0), ("e2", 35, 3.5, -2.0))
    signals = {}
    for i, (name, N, T, x0) in enumerate(experiments):
        restart = {"continuous": False, "initial": {"x": x0}} if i else {}
        ph = prob.phase(name, N=N, duration=T, **restart)
        ph.ode(x, -k * x)
        data = prob.signal(f"data_{name}", 1)
        ph.running_cost((x - data) ** 2)
    for name, N, T, x0 in experiments:
        measured = x0 * (1 + k_true * T / N) ** -np.arange(N + 1.0)  # implicit Euler
        signals[f"data_{name}"] = {
            other: (measured[:, None] if other == name else np.zeros((n + 1, 1)))
            for other, n, _, _ in experiments
        }
    plan = solve(prob, signals=signals)
    assert plan.success, plan.summary()
    assert plan.p("k")[0] == pytest.approx(k_true, rel=1e-6)
    assert plan.x("x", "e2")[0, 0] == pytest.approx(-2.0)
    assert plan.x("x").shape[0] == 21 + 36  # the restart node is kept
    assert plan.t().size == 57 and plan.restarts == ["e2"]
    with pytest.raises(ProblemError, match="continuous=False"):
        prob.phase("e3", N=5, duration=1.0, initial={"x": 0.0})


def test_dynamics_rows_are_the_implicit_euler_residuals_computed_by_hand(cartpole):
    from toolkit.transcription import Transcription

    N, dt = 12, 0.05
    tr = Transcription(cartpole.swing_up(N=N, dt=dt))
    rng = np.random.default_rng(3)
    w = rng.normal(size=tr.layout.size)
    pv = tr.parameters()
    g = np.array(tr.g_fun(w, pv)).ravel()
    dyn = tr.groups.take(g, "dynamics").reshape(N, 4)  # one column of 4 rows per interval
    q = tr.layout.get(w, "q")
    v = tr.layout.get(w, "v")
    u = tr.layout.get(w, "u")[:, 0]
    par = cartpole.Params()
    for k in range(N):
        m, rhs = cartpole.mass_matrix_rhs(q[k + 1], v[k + 1], u[k], par)
        m, rhs = np.array(m), np.array(rhs).ravel()
        # rows: h·(q̇ − v) and h·(M v̇ − rhs) with backward differences at the interval end
        expected = np.r_[q[k + 1] - q[k] - dt * v[k + 1], m @ (v[k + 1] - v[k]) - dt * rhs]
        np.testing.assert_allclose(dyn[k], expected, rtol=1e-12, atol=1e-12)
    assert tr.groups.take(g, "terminal").size == 4
    np.testing.assert_allclose(tr.groups.take(g, "terminal"), np.r_[q[-1], v[-1]])


def test_the_nlp_has_one_complementarity_row_per_pair_and_grid_point_or_per_step(cartpole):
    from toolkit.transcription import Transcription

    N = 10
    per_pair = Transcription(cartpole.soft_walls(N=N), "per_pair")
    per_step = Transcription(cartpole.soft_walls(N=N), "per_step")
    penalty = Transcription(cartpole.soft_walls(N=N), "penalty")
    assert per_pair.n_pairs == per_step.n_pairs == penalty.n_pairs == 2 * N
    count = {
        name: sum(b - a for a, b in t.groups.ranges.get("complementarity", []))
        for name, t in (("pair", per_pair), ("step", per_step), ("penalty", penalty))
    }
    assert count == {"pair": 2 * N, "step": N, "penalty": 0}
    # at any point the rows are the products of the pair sides, summed per step for 2b
    w = np.random.default_rng(0).uniform(0.1, 1.0, per_pair.layout.size)
    pv = per_pair.parameters()
    a, b = (np.array(x).ravel() for x in per_pair.comp_fun(w, pv))
    g1 = np.array(per_pair.g_fun(w, pv)).ravel()
    g2 = np.array(per_step.g_fun(w, pv)).ravel()
    np.testing.assert_allclose(per_pair.groups.take(g1, "complementarity"), a * b, rtol=1e-12)
    np.testing.assert_allclose(
        per_step.groups.take(g2, "complementarity"), (a * b).reshape(N, 2).sum(1), rtol=1e-12
    )


def test_an_expression_using_another_phases_local_variable_is_refused():
    prob = Problem("cross")
    x = prob.state("x", 1, initial=0.0)
    a = prob.phase("a", N=3, duration=1.0)
    b = prob.phase("b", N=3, duration=1.0)
    lam = a.algebraic("lam", 1, lb=0.0)
    a.ode(x, lam)
    b.ode(x, lam)  # lam belongs to phase a
    with pytest.raises(ProblemError, match="another phase"):
        solve(prob)
