"""Problem statements: declarations, dynamics rows, symbols, terminal constraints and costs."""

import casadi as ca
import numpy as np
import pytest

from toolkit.errors import ProblemError, ShapeError
from toolkit.problem import Problem
from toolkit.solve import solve


def test_mismatched_dynamics_sizes_are_refused():
    prob = Problem("bad_dyn")
    x = prob.state("x", 2)
    ph = prob.phase("run", N=5, duration=1.0)
    with pytest.raises(ShapeError, match="rhs has 1 rows, state has 2"):
        ph.ode(x, x[0])
    ph.dae(prob.der(x)[0] - x[1])
    with pytest.raises(ProblemError, match="1 differential rows .* for 2 states"):
        solve(prob)


def test_undeclared_symbols_and_derivatives_outside_dae_are_refused():
    prob = Problem("bad_sym")
    x = prob.state("x", 1)
    ph = prob.phase("run", N=5, duration=1.0)
    with pytest.raises(ProblemError, match="undeclared symbols"):
        ph.running_cost(ca.SX.sym("z") ** 2)
    with pytest.raises(ProblemError, match="derivatives"):
        ph.path(prob.der(x))


def test_final_states_of_several_sizes_and_terminal_expressions_mix():
    prob = Problem("mixed_terminal")
    x = prob.state("x", 2, initial=[0.0, 0.0])
    z = prob.state("z", 1, initial=0.0)
    u = prob.control("u", 3, lb=-5, ub=5)
    ph = prob.phase("go", N=20, duration=1.0)
    ph.ode(x, u[:2])
    ph.ode(z, u[2])
    ph.running_cost(ca.sumsqr(u))
    prob.terminal(x[0] + z, 1.0)
    prob.final_state(z, 0.5)
    prob.final_state(x, [0.5, -0.5])
    plan = solve(prob)
    assert plan.success
    np.testing.assert_allclose(plan.x("x")[-1], [0.5, -0.5], atol=1e-8)
    np.testing.assert_allclose(plan.x("z")[-1], [0.5], atol=1e-8)


def test_a_variable_declared_twice_is_refused():
    prob = Problem("twice")
    prob.state("x", 1)
    with pytest.raises(ProblemError, match="'x' declared twice"):
        prob.control("x", 1)


def test_soft_terminal_constraints_approach_the_hard_solution_as_the_weight_grows(di):
    hard = solve(di())
    errors = []
    for weight in (1e2, 1e4, 1e6):
        soft = di()
        soft.soften_terminal(weight)
        assert soft.terminal_constraints == []
        plan = solve(soft)
        assert plan.success
        errors.append(abs(plan.x("x")[-1, 0] - 1.0))
    # a quadratic penalty misses the goal by O(1/weight): each 100x weight gives ~100x less
    assert errors[0] > 30 * errors[1] > 900 * errors[2] > 0
    assert errors[2] < 1e-4
    assert plan.stats["objective"] == pytest.approx(hard.stats["objective"], rel=1e-3)


def test_complementarity_in_a_radau_phase_is_refused_when_solving():
    prob = Problem("radau_pairs")
    x = prob.state("x", 1, initial=0.0)
    prob.algebraic("a", 1, lb=0.0)
    prob.algebraic("b", 1, lb=0.0)
    ph = prob.phase("run", N=5, duration=1.0, scheme="radau3")
    ph.ode(x, 1.0)
    ph.complementarity(("a", "lower"), ("b", "lower"))
    with pytest.raises(ProblemError, match="implicit_euler"):
        solve(prob)


def test_stacked_vectors_and_bounds_follow_the_declaration_order():
    prob = Problem("order")
    prob.state("b", 2, lb=[-1, -2], ub=[1, 2])
    prob.state("a", 1, lb=-3, ub=3)
    lo, hi = prob.bounds("state")
    np.testing.assert_array_equal(lo, [-1, -2, -3])
    np.testing.assert_array_equal(hi, [1, 2, 3])
    assert prob.names("state") == ["b", "a"] and prob.size("state") == 3
    assert str(prob.vector("state")) == "[b_0, b_1, a]"
