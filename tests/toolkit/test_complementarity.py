"""Complementarity pairs: the sign rule, bound and expression pairs solved, the δ schedule."""

import numpy as np
import pytest

from toolkit.complementarity import Homotopy, Pair, Side, residuals
from toolkit.errors import ProblemError, SolverOptionError
from toolkit.problem import Problem
from toolkit.solve import SolveOptions, solve


def test_complementarity_sign_rule_for_mixed_bounds():
    same = Pair("a", 0, Side.LOWER, 0.0, "b", 0, Side.LOWER, 0.0)
    mixed = Pair("a", 0, Side.LOWER, 0.0, "b", 0, Side.UPPER, 1.0)
    assert same.alpha == 1.0 and mixed.alpha == -1.0
    assert mixed.raw_product(0.5, 0.2) == pytest.approx(0.5 * 0.8)
    da, db = mixed.sides(0.5, 0.2)
    assert (da, db) == (0.5, pytest.approx(0.8))


def test_upper_bound_pairs_solve_to_complementarity():
    # 0 <= y1 ⊥ (1 - y2) >= 0 with y1 + y2 = 1 + x and x pushed around by the cost
    prob = Problem("mixed")
    x = prob.state("x", 1, initial=0.0)
    u = prob.control("u", 1, lb=-1, ub=1)
    prob.algebraic("y1", 1, lb=0.0, ub=10.0)
    prob.algebraic("y2", 1, lb=-10.0, ub=1.0)
    y1, y2 = prob.blocks["y1"].sym, prob.blocks["y2"].sym
    ph = prob.phase("run", N=20, duration=1.0)
    ph.ode(x, u)
    ph.equation(y1 + y2 - 1.0 - x)
    ph.complementarity(("y1", "lower"), ("y2", "upper"))
    ph.running_cost((x - 0.5) ** 2 + y1**2 + 0.01 * u**2)
    plan = solve(prob)
    assert plan.success, plan.summary()
    y1v, y2v = plan.y("y1")[:, 0], plan.y("y2")[:, 0]
    assert np.max(np.minimum(y1v, 1.0 - y2v)) <= 1e-6
    assert plan.stats["n_pairs"] == 20


def test_expression_pairs_are_lifted_and_satisfied():
    prob = Problem("expr_pair")
    x = prob.state("x", 1, initial=1.0)
    lam = prob.algebraic("lam", 1, lb=0.0)
    u = prob.control("u", 1, lb=-3, ub=3)
    ph = prob.phase("run", N=20, duration=2.0)
    ph.ode(x, u + lam)  # lam pushes x up when it reaches 0 (a floor)
    ph.complementarity(lam, x)
    ph.running_cost((x + 1.0) ** 2 + 0.01 * u**2)
    plan = solve(prob)
    assert plan.success
    assert plan.x("x").min() >= -1e-8
    assert plan.stats["max_complementarity_residual"] <= 1e-6


def test_a_pair_naming_an_unbounded_variable_is_refused():
    prob = Problem("bad_pair")
    prob.algebraic("lam", 1, lb=0.0)
    prob.algebraic("free", 1)
    ph = prob.phase("run", N=5, duration=1.0)
    with pytest.raises(ProblemError, match="'free'.*no finite lower bound"):
        ph.complementarity(("lam", "lower"), ("free", "lower"))


def test_the_delta_schedule_is_geometric_from_delta0_down_to_delta_min_then_the_floor():
    h = Homotopy(delta0=1.0, factor=0.1, delta_min=1e-8, delta_floor=1e-12)
    d = np.array(h.deltas())
    np.testing.assert_allclose(d, 10.0 ** -np.arange(9), rtol=1e-12)
    np.testing.assert_allclose(h.extension(), [1e-9, 1e-10, 1e-11, 1e-12], rtol=1e-12)
    # a stop that is not a power of the factor is still reached, never passed
    d = Homotopy(delta0=1.0, factor=0.3, delta_min=0.05).deltas()
    assert d[-1] == 0.05 and all(a > b for a, b in zip(d, d[1:], strict=False))


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"factor": 2.0}, "factor"),
        ({"delta_min": 2.0}, "delta_min <= delta0"),
        ({"delta_floor": 1.0}, "delta_floor"),
        ({"tol": 0.0}, "tol"),
    ],
)
def test_bad_homotopies_are_refused(kwargs, words):
    with pytest.raises(SolverOptionError, match=words):
        Homotopy(**kwargs)


def test_residuals_are_the_largest_product_and_the_largest_smaller_side():
    a, b = np.array([0.0, 1e-3, 2.0]), np.array([5.0, 1e-3, 0.0])
    r = residuals(a, b)
    assert r["max_abs_product"] == pytest.approx(1e-6)
    assert r["max_min"] == pytest.approx(1e-3)
    assert r["residual"] == pytest.approx(1e-6 / (2.0 * 5.0))  # relative to the largest sides
    assert residuals(np.zeros(0), np.zeros(0))["residual"] == 0.0


def test_the_stop_test_scales_with_large_sides_but_never_below_absolute():
    a, b = np.array([1e-4, 0.3]), np.array([1e-4, 0.0])
    assert residuals(a, b)["residual"] == pytest.approx(1e-8)  # sides below 1: absolute
    a, b = np.array([2.0, 1e-3]), np.array([0.0, 1e-3])  # a force [N] ⊥ a gap [m]
    r = residuals(a, b)["residual"]
    assert r == pytest.approx(5e-7) and residuals(10 * a, b)["residual"] == pytest.approx(r)


def test_the_exact_mpcc_point_of_the_soft_wall_cartpole_is_recognised_as_solved(cartpole):
    # δ from 0.1: the floor's schedule; the pair sides vanish together at several nodes
    opts = SolveOptions(homotopy=Homotopy(delta0=0.1))
    plan = solve(cartpole.soft_walls(N=100), opts)
    lam, s = plan.y("lam"), plan.y("s")
    prod = np.max(lam * s) / (max(1.0, lam.max()) * max(1.0, s.max()))
    assert plan.success and plan.stats["max_complementarity_residual"] == pytest.approx(prod)
    assert prod <= 1e-6 and plan.stats["audit"]["checks"]["complementarity"]


def test_a_homotopy_stopped_before_complementarity_is_never_solved(cartpole):
    hom = Homotopy(delta0=0.1, delta_min=1e-2, delta_floor=1e-2)
    plan = solve(cartpole.soft_walls(N=100), SolveOptions(homotopy=hom))
    assert plan.stats["ipopt_statuses"][-1] == "Solve_Succeeded"
    assert plan.stats["max_complementarity_residual"] > hom.tol
    assert plan.status == "complementarity_not_reached" and not plan.success


def test_sides_are_unknown_unless_lower_or_upper():
    assert Side.parse("UPPER") is Side.UPPER
    with pytest.raises(ProblemError, match="'lower' or 'upper'"):
        Side.parse("middle")


def test_the_default_and_the_penalty_reformulation_reach_the_same_cost_on_the_soft_walls(
    cartpole,
):
    # each with the schedule it gets by default: 2a from 1e-2 by x0.01, the penalty from 1 by x0.1
    default = solve(cartpole.soft_walls(N=100))
    penalty = solve(cartpole.soft_walls(N=100), SolveOptions(reformulation="penalty"))
    assert default.success and penalty.success and default.stats["reformulation"] == "per_pair"
    assert [e["delta"] for e in default.stats["homotopy_log"]] == pytest.approx(
        [1e-2, 1e-4, 1e-6, 1e-8]
    )
    assert penalty.stats["objective"] == pytest.approx(default.stats["objective"], rel=1e-4)
    for plan in (default, penalty):
        assert plan.stats["max_complementarity_residual"] <= 1e-6
        assert plan.stats["max_dynamics_defect"] <= 1e-6
