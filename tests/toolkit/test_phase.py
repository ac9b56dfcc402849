"""Phases: grid and duration statements, local variables, external functions, dynamics rows."""

import casadi as ca
import numpy as np
import pytest

from toolkit.errors import ProblemError, ShapeError
from toolkit.problem import Problem


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"N": 0, "duration": 1.0}, "N must"),
        ({"N": 10, "duration": -1.0}, "positive"),
        ({"N": 10, "duration": 1.0, "scheme": "rk4"}, "scheme"),
        ({"N": 10, "duration": (2.0, 1.0)}, "0 < lo <= hi"),
        ({"N": 10, "duration": (1.0, 2.0), "duration_guess": 3.0}, "outside"),
        ({"N": 10, "duration": (1.0,)}, r"\(lo, hi\)"),
    ],
)
def test_bad_phase_statements_raise_errors_that_name_the_problem(kwargs, words):
    with pytest.raises(ProblemError, match=words):
        Problem("bad").phase("a", **kwargs)


def test_a_free_duration_is_bounded_and_guessed_at_its_midpoint():
    ph = Problem("free").phase("a", N=10, duration=(1.0, 3.0))
    assert ph.free_duration and ph.duration_bounds == (1.0, 3.0) and ph.duration_guess == 2.0


def test_a_duration_constant_sets_the_duration_and_must_be_a_positive_scalar():
    prob = Problem("const")
    prob.constant("H", 1, value=2.5)
    prob.constant("V", 2, value=1.0)
    prob.constant("Z", 1, value=0.0)
    ph = prob.phase("a", N=10, duration="H")
    assert ph.duration == 2.5 and ph.duration_constant == "H" and not ph.free_duration
    with pytest.raises(ProblemError, match="scalar"):
        prob.phase("b", N=10, duration="V")
    with pytest.raises(ProblemError, match="positive"):
        prob.phase("c", N=10, duration="Z")


def test_ode_rows_are_the_derivative_minus_the_right_hand_side():
    prob = Problem("ode")
    x = prob.state("x", 2)
    ph = prob.phase("a", N=5, duration=1.0)
    ph.ode(x, ca.vertcat(x[1], -x[0]))
    (row,) = ph.dae_rows
    f = ca.Function("r", [prob.der(x), x], [row])
    np.testing.assert_allclose(np.array(f([1.0, 2.0], [3.0, 4.0])).ravel(), [1 - 4, 2 + 3])


def test_phase_local_variables_cannot_be_paired_in_another_phase():
    prob = Problem("local")
    x = prob.state("x", 1)
    a = prob.phase("a", N=5, duration=1.0)
    b = prob.phase("b", N=5, duration=1.0)
    for ph in (a, b):
        ph.ode(x, 0.0)
    a.algebraic("lam", 1, lb=0.0)
    b.algebraic("gap", 1, lb=0.0)
    with pytest.raises(ProblemError, match="local to phase 'a'"):
        b.complementarity(("lam", "lower"), ("gap", "lower"))


def test_external_functions_need_matching_argument_sizes_and_bounds():
    prob = Problem("ext")
    x = prob.state("x", 2)
    ph = prob.phase("a", N=5, duration=1.0)
    z = ca.MX.sym("z", 2)
    fun = ca.Function("norm2", [z], [ca.sumsqr(z)])
    with pytest.raises(ShapeError, match="arg 0"):
        ph.external(fun, [x[0]], 0.0, 1.0)
    with pytest.raises(ProblemError, match="lb > ub"):
        ph.external(fun, [x], 1.0, 0.0)
    with pytest.raises(ProblemError, match="casadi Function"):
        ph.external(lambda v: v, [x], 0.0, 1.0)
