"""Receding-horizon re-planning and TVLQR tracking against a mismatched cart-pole."""

import dataclasses

import numpy as np
import pytest

from tasks.cartpole import problem as cartpole
from toolkit.control.feedback import LinearFeedback
from toolkit.control.mpc import HorizonRequest, RecedingHorizon, plan_controls
from toolkit.solve import Solver

PAR = cartpole.CartPoleParams()
TRUE = dataclasses.replace(PAR, mp=1.2 * PAR.mp, mc=0.9 * PAR.mc)  # the "real" system
T_END, PERIOD = 3.3, 0.033


def f_true(x, u):
    """Cart-pole with the true masses, numpy (θ = 0 down)."""
    th, v, w = x[1], x[2], x[3]
    mc, mp, lc = TRUE.mc, TRUE.mp, TRUE.com
    M = np.array([[mc + mp, mp * lc * np.cos(th)], [mp * lc * np.cos(th), mp * lc**2]])
    rhs = np.array([u + mp * lc * np.sin(th) * w**2, -mp * 9.81 * lc * np.sin(th)])
    return np.concatenate([[v, w], np.linalg.solve(M, rhs)])


def simulate(policy, dt=0.002):
    """RK4 at dt; the policy is called every control period with (t, x, period index)."""
    x = np.zeros(4)
    per = int(round(PERIOD / dt))
    u = 0.0
    for i in range(int(round(T_END / dt))):
        if i % per == 0:
            u = policy(i * dt, x.copy(), i // per)
        k1 = f_true(x, u)
        k2 = f_true(x + dt / 2 * k1, u)
        k3 = f_true(x + dt / 2 * k2, u)
        k4 = f_true(x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def shrinking_problem(N=50):
    return cartpole.swing_up(N=N, dt=T_END / N, params=PAR, horizon_constant=True)


@pytest.fixture(scope="module")
def nominal():
    solver = Solver(cartpole.swing_up(N=100, dt=PERIOD))
    plan = solver.solve()
    assert plan.success
    return solver, plan


def run_closed_loop(nominal_plan, budget=None, every=3):
    def builder(t, state):
        return HorizonRequest(
            key="shrink",
            problem=shrinking_problem,
            initial=state,
            constants={"H": max(T_END - t, 0.3)},
        )

    rh = RecedingHorizon(builder, time_budget_s=budget, control_names=["u"])
    rh.set_plan(nominal_plan, 0.0)

    def policy(t, x, k):
        if k % every == 0 and T_END - t > 0.3:
            rh.replan(t, {"q": x[:2], "v": x[2:]})
        return float(rh.control(t)["u"][0])

    return simulate(policy), rh


def upright_error(x):
    return abs(x[1] - np.pi) + abs(x[0])


def test_re_planning_reaches_upright_where_open_loop_falls(nominal):
    _, plan = nominal
    x_ol = simulate(lambda t, x, k: float(plan_controls(plan, t)["u"][0]))
    x_cl, rh = run_closed_loop(plan)
    assert upright_error(x_ol) > 1.0, x_ol
    assert upright_error(x_cl) < 0.1, x_cl
    s = rh.summary()
    assert s["replans"] >= 25 and s["fallbacks"] == 0


def test_a_solve_over_its_time_budget_falls_back_to_the_previous_plan(nominal):
    _, plan = nominal
    x, rh = run_closed_loop(plan, budget=1e-6)
    s = rh.summary()
    assert s["replans"] >= 25
    assert s["fallbacks"] == s["replans"]
    assert all(r.reason for r in rh.records)
    # the run went on with the nominal controls: same as open loop
    x_ol = simulate(lambda t, xx, k: float(plan_controls(plan, t)["u"][0]))
    np.testing.assert_allclose(x, x_ol, atol=1e-9)


def test_closed_loop_is_deterministic(nominal):
    _, plan = nominal
    a, rha = run_closed_loop(plan, every=6)
    b, rhb = run_closed_loop(plan, every=6)
    np.testing.assert_array_equal(a, b)
    assert [r.iterations for r in rha.records] == [r.iterations for r in rhb.records]


def test_tvlqr_tracking_beats_open_loop(nominal):
    solver, plan = nominal
    fb = LinearFeedback(solver, plan, Q=[10, 10, 1, 1], R=[0.1])
    assert len(fb.K) == 100 and fb.K[0].shape == (1, 4)
    x_fb = simulate(lambda t, x, k: float(fb.control(t, x)["u"][0]))
    x_ol = simulate(lambda t, x, k: float(plan_controls(plan, t)["u"][0]))
    assert upright_error(x_fb) < 0.5 * upright_error(x_ol)
    assert abs(x_fb[1] - np.pi) < 0.2


def test_linearisation_matches_finite_differences_of_the_step(nominal):
    solver, plan = nominal
    fb = LinearFeedback(solver, plan, Q=1.0, R=1.0)
    # finite differences of one implicit-Euler step of the planner's model
    k, h = 40, PERIOD
    x0 = fb.x_nom[k]
    u0 = fb.u_nom[k]

    import casadi as ca

    x1s, xs, us = ca.SX.sym("x1", 4), ca.SX.sym("x", 4), ca.SX.sym("u")
    M, rhs = cartpole.mass_matrix_rhs(x1s[:2], x1s[2:], us, PAR)
    G = ca.vertcat(x1s[:2] - xs[:2] - h * x1s[2:], M @ (x1s[2:] - xs[2:]) - h * rhs)
    newton = ca.rootfinder(
        "step", "newton", ca.Function("G", [x1s, ca.vertcat(xs, us)], [G]), {"abstol": 1e-14}
    )

    def step(x, u):
        return np.array(newton(fb.x_nom[k + 1], np.concatenate([x, u]))).ravel()

    eps = 1e-6
    A_fd = np.column_stack(
        [(step(x0 + eps * e, u0) - step(x0 - eps * e, u0)) / (2 * eps) for e in np.eye(4)]
    )
    B_fd = (step(x0, u0 + eps) - step(x0, u0 - eps)) / (2 * eps)
    np.testing.assert_allclose(fb.A[k], A_fd, atol=1e-6)
    np.testing.assert_allclose(fb.B[k][:, 0], B_fd, atol=1e-6)


def test_bad_weights_and_budgets_are_refused(nominal):
    from toolkit.errors import ProblemError

    solver, plan = nominal
    with pytest.raises(ProblemError, match="Q"):
        LinearFeedback(solver, plan, Q=np.ones(3), R=1.0)
    with pytest.raises(ProblemError, match="time_budget_s"):
        RecedingHorizon(lambda t, s: None, time_budget_s=0.0)
    with pytest.raises(ProblemError, match="no plan"):
        RecedingHorizon(lambda t, s: None).control(0.0)
