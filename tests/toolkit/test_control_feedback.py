"""TVLQR tracking around a cart-pole swing-up: linearisation, gains, closed-loop tracking."""

import dataclasses

import casadi as ca
import numpy as np
import pytest

from toolkit.control.feedback import LinearFeedback
from toolkit.control.mpc import plan_controls
from toolkit.errors import ProblemError
from toolkit.solve import Solver

PERIOD = 0.033


@pytest.fixture(scope="module")
def nominal(cartpole):
    solver = Solver(cartpole.swing_up(N=100, dt=PERIOD))
    plan = solver.solve()
    assert plan.success
    return solver, plan


def simulate(f, policy, t_end=3.3, dt=0.002):
    """RK4 at dt with the control held over each period; policy(t, x) -> u."""
    x = np.zeros(4)
    per = int(round(PERIOD / dt))
    u = 0.0
    for i in range(int(round(t_end / dt))):
        if i % per == 0:
            u = policy(i * dt, x.copy())
        k1 = f(x, u)
        k2 = f(x + dt / 2 * k1, u)
        k3 = f(x + dt / 2 * k2, u)
        k4 = f(x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_tvlqr_tracking_beats_open_loop_on_a_mismatched_system(cartpole, nominal):
    solver, plan = nominal
    par = cartpole.Params()
    true = dataclasses.replace(par, mp=1.2 * par.mp, mc=0.9 * par.mc)

    def f(x, u):
        return cartpole.f(x, u, true)

    fb = LinearFeedback(solver, plan, Q=[10, 10, 1, 1], R=[0.1])
    assert len(fb.K) == 100 and fb.K[0].shape == (1, 4)
    x_fb = simulate(f, lambda t, x: float(fb.control(t, x)["u"][0]))
    x_ol = simulate(f, lambda t, x: float(plan_controls(plan, t)["u"][0]))

    def error(x):
        return abs(x[1] - np.pi) + abs(x[0])

    assert error(x_fb) < 0.5 * error(x_ol)
    assert abs(x_fb[1] - np.pi) < 0.2


def test_linearisation_matches_finite_differences_of_the_step(cartpole, nominal):
    solver, plan = nominal
    fb = LinearFeedback(solver, plan, Q=1.0, R=1.0)
    # finite differences of one implicit-Euler step of the planner's model, solved by Newton
    k, h = 40, PERIOD
    x0, u0 = fb.x_nom[k], fb.u_nom[k]
    x1s, xs, us = ca.SX.sym("x1", 4), ca.SX.sym("x", 4), ca.SX.sym("u")
    M, rhs = cartpole.mass_matrix_rhs(x1s[:2], x1s[2:], us, cartpole.Params())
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


def test_first_gain_matches_the_batch_least_squares_lq_solution(nominal):
    solver, plan = nominal
    q, r = np.array([10.0, 10.0, 1.0, 1.0]), 0.1
    fb = LinearFeedback(solver, plan, Q=q, R=[r])
    A, B, N, nx = fb.A, fb.B, len(fb.A), 4
    # dx_k = Sx_k dx0 + Su_k du: stack the linearised steps, then minimise the LQ cost
    Sx, Su = [np.eye(nx)], [np.zeros((nx, N))]
    for k in range(N):
        Sx.append(A[k] @ Sx[-1])
        nxt = A[k] @ Su[-1]
        nxt[:, k] += B[k][:, 0]
        Su.append(nxt)
    Sx, Su = np.vstack(Sx), np.vstack(Su)
    Qbar = np.kron(np.eye(N + 1), np.diag(q))  # stage weights on x_0..x_N, terminal Qf = Q
    H = Su.T @ Qbar @ Su + r * np.eye(N)
    rng = np.random.default_rng(0)
    for dx0 in rng.standard_normal((3, nx)):
        du = np.linalg.solve(H, -Su.T @ Qbar @ Sx @ dx0)
        np.testing.assert_allclose(du[0], -(fb.K[0] @ dx0)[0], rtol=1e-6, atol=1e-9)


def test_bad_weights_and_a_foreign_plan_are_refused(cartpole, nominal):
    solver, plan = nominal
    with pytest.raises(ProblemError, match="Q"):
        LinearFeedback(solver, plan, Q=np.ones(3), R=1.0)
    other = Solver(cartpole.swing_up(N=10, dt=0.33))
    with pytest.raises(ProblemError, match="does not belong"):
        LinearFeedback(other, plan, Q=1.0, R=1.0)
