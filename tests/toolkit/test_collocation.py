"""Radau IIA and implicit Euler steps: order of accuracy and the collocation matrices."""

import casadi as ca
import numpy as np
import pytest

from toolkit.problem import Problem
from toolkit.solve import solve


def test_radau_iia_shows_high_order_on_a_smooth_problem_with_a_known_solution():
    def final_error(N):
        prob = Problem("oscillator")
        q = prob.state("q", 2, initial=[1.0, 0.0])
        ph = prob.phase("run", N=N, duration=2.0, scheme="radau3")
        ph.ode(q, ca.vertcat(q[1], -q[0]))
        plan = solve(prob)
        assert plan.success
        return np.abs(plan.x("q")[-1] - [np.cos(2.0), -np.sin(2.0)]).max()

    errs = [final_error(N) for N in (4, 8, 16)]
    assert errs[0] / errs[1] >= 8 and errs[1] / errs[2] >= 8, errs
    # implicit Euler on the same problem is only first order
    prob = Problem("oscillator_ie")
    q = prob.state("q", 2, initial=[1.0, 0.0])
    ph = prob.phase("run", N=16, duration=2.0)
    ph.ode(q, ca.vertcat(q[1], -q[0]))
    ie = np.abs(solve(prob).x("q")[-1] - [np.cos(2.0), -np.sin(2.0)]).max()
    assert ie > 100 * errs[2]


def test_radau_and_implicit_euler_agree_on_the_double_integrator(di):
    a = solve(di(N=60))
    b = solve(di(N=20, scheme="radau3"))
    assert a.success and b.success
    assert abs(a.stats["objective"] - b.stats["objective"]) / b.stats["objective"] < 0.05
    # optimum with piecewise-constant u on N intervals: 12 D^2 / T^3 · N^2 / (N^2 - 1)
    assert b.stats["objective"] == pytest.approx(12.0 / 8.0 * 400 / 399, rel=1e-8)


def test_radau_weights_integrate_and_the_matrix_differentiates_polynomials_exactly():
    from toolkit.collocation import RADAU_B, RADAU_D
    from toolkit.layout import RADAU_TAU

    tau = RADAU_TAU
    for deg in range(5):  # 3-point Radau quadrature is exact up to degree 2·3 − 2 = 4
        assert RADAU_B @ tau[1:] ** deg == pytest.approx(1.0 / (deg + 1), abs=1e-14)
    assert abs(RADAU_B @ tau[1:] ** 5 - 1.0 / 6) > 1e-4
    for deg in range(4):  # the interpolant through 4 points reproduces cubics
        np.testing.assert_allclose(RADAU_D @ tau**deg, deg * tau[1:] ** max(deg - 1, 0), atol=1e-12)
    np.testing.assert_allclose(tau[1:3], np.sort(np.roots([10, -8, 1])), atol=1e-15)
