"""The interior-point re-plan path against Ipopt on small problems, its fallback and refusals."""

import casadi as ca
import numpy as np
import pytest

from toolkit.control import compiled
from toolkit.control.interior import Interior, InteriorError, InteriorPoint, InteriorSolver
from toolkit.control.replanning import Replanning
from toolkit.errors import ProblemError
from toolkit.problem import Problem
from toolkit.solve import SolveOptions, Solver

REPLAN = SolveOptions(reformulation="penalty", warm_start_duals=True)
"""Re-plan options as the pushing closed loop uses them: warm duals, the penalty form."""


@pytest.fixture(scope="module")
def short_move(di):
    """The double integrator over 1.5 s: the force bound |u| <= 2 is active at the start."""
    solver = Solver(di(N=40, duration=1.5), REPLAN)
    nominal = solver.solve()
    assert nominal.success and np.isclose(np.abs(nominal.u("u")).max(), 2.0, atol=1e-6)
    return solver, nominal


@pytest.mark.parametrize("initial", [{"x": [0.05], "v": [0.1]}, {"x": [-0.02], "v": [0.05]}])
def test_a_perturbed_re_plan_reaches_ipopts_solution_with_the_bound_active(short_move, initial):
    solver, nominal = short_move
    ref = solver.solve(guess=nominal, initial=initial)
    path = InteriorSolver(solver.problem, REPLAN)
    plan = path.attempt(guess=nominal, initial=initial)
    assert ref.success and plan.success, plan.summary()
    assert plan.stats["replan_solver"] == "interior" and 1 <= plan.stats["iterations"] <= 30
    assert plan.stats["objective"] == pytest.approx(ref.stats["objective"], rel=1e-6)
    assert np.abs(plan.u("u") - ref.u("u")).max() <= 1e-4
    assert np.abs(plan.x("x") - ref.x("x")).max() <= 1e-5
    assert plan.stats["max_dynamics_defect"] <= 1e-10
    # its multipliers are Ipopt's, in casadi's signs: the force bound pulls where it is active
    assert (
        np.sign(plan.lam_x[np.abs(plan.lam_x) > 1e-3]).tolist()
        == np.sign(ref.lam_x[np.abs(ref.lam_x) > 1e-3]).tolist()
    )


def test_its_warm_multipliers_come_from_the_previous_plan_or_the_duals_given(short_move):
    solver, nominal = short_move
    path = InteriorSolver(solver.problem, REPLAN)
    initial = {"x": [0.02], "v": [0.05]}
    as_plan = path.attempt(guess=nominal, initial=initial)
    guess = {"x": nominal.x("x"), "v": nominal.x("v"), "u": nominal.u("u")}
    as_duals = path.attempt(guess=guess, initial=initial, duals=(nominal.lam_x, nominal.lam_g))
    cold = path.attempt(guess=guess, initial=initial)
    assert as_plan.success and as_duals.success and cold.success
    assert as_duals.stats["iterations"] == as_plan.stats["iterations"]
    assert np.abs(as_duals.w - as_plan.w).max() <= 1e-12
    assert np.abs(cold.w - as_plan.w).max() > 0  # without multipliers it starts elsewhere


def test_a_failed_attempt_falls_back_to_ipopt_and_says_so(short_move):
    solver, nominal = short_move
    initial = {"x": [0.05], "v": [0.1]}
    one = Interior(interior_iterations=1, interior_per_call=1)
    plan = InteriorSolver(solver.problem, REPLAN, one).solve(guess=nominal, initial=initial)
    assert plan.success and plan.stats["replan_solver"] == "ipopt"
    # the attempt and its retry with the larger barrier parameter: one iteration each
    assert (
        plan.stats["realtime_status"] == "not_converged" and plan.stats["realtime_iterations"] == 2
    )
    once = Interior(interior_iterations=1, interior_per_call=1, interior_retry_mu=None)
    plan = InteriorSolver(solver.problem, REPLAN, once).solve(guess=nominal, initial=initial)
    assert plan.success and plan.stats["realtime_iterations"] == 1
    alone = Interior(interior_iterations=1, interior_per_call=1, interior_fallback=False)
    failed = InteriorSolver(solver.problem, REPLAN, alone).solve(guess=nominal, initial=initial)
    assert not failed.success and failed.stats["replan_solver"] == "interior"


def test_the_interior_path_refuses_external_functions():
    prob = Problem("with_external")
    p = prob.state("p", 1, initial=0.0)
    u = prob.control("u", 1, lb=-1, ub=1)
    x = ca.MX.sym("x")
    ph = prob.phase("go", N=5, duration=1.0)
    ph.ode(p, u)
    ph.running_cost(u**2)
    ph.external(ca.Function("sq", [x], [x**2]), [p], -np.inf, 4.0)
    with pytest.raises(InteriorError, match="external"):
        InteriorSolver(prob, SolveOptions())


@pytest.mark.parametrize(
    "bad",
    [
        {"interior_iterations": 0},
        {"interior_per_call": 2.5},
        {"interior_tol": 0.0},
        {"interior_mu_init": float("nan")},
        {"interior_bound_push": 1.5},
        {"interior_retry_mu": 0.0},
        {"interior_retry_mu": "1e-2"},
        {"interior_compile": 1},
        {"interior_fallback": "yes"},
    ],
)
def test_interior_settings_refuse_values_that_make_no_sense(bad):
    with pytest.raises(ProblemError, match=next(iter(bad))):
        Interior(**bad)


def test_the_iterations_run_in_whole_calls():
    assert Interior().calls() == 5  # 30 iterations, 6 per call
    assert Interior(interior_iterations=7, interior_per_call=3).calls() == 3
    with pytest.raises(ProblemError, match="Interior"):
        Replanning(interior={"interior_iterations": 5})


def _double_well():
    """(a² - 1)² + b² under -10 <= a + b <= 10: minima at a = ±1, a saddle at a = 0."""
    w, p = ca.SX.sym("w", 2), ca.SX.sym("p", 0)
    nlp = {"x": w, "p": p, "f": (w[0] ** 2 - 1) ** 2 + w[1] ** 2, "g": w[0] + w[1]}
    bounds = (np.array([-10.0]), np.array([10.0]), np.full(2, -5.0), np.full(2, 5.0))
    return InteriorPoint(nlp, *bounds, Interior(), 1e-10), bounds


@pytest.mark.parametrize(("start", "saddle"), [(0.8, 0), (-1.3, 0), (0.0, 1)])
def test_a_kkt_point_that_is_not_a_minimum_is_not_called_converged(start, saddle):
    ipm, (lbg, ubg, lbx, ubx) = _double_well()
    res = ipm.solve(np.array([start, 0.2]), lbx, ubx, np.zeros(0), lbg, ubg)
    assert res.error <= 1e-8  # a KKT point in each case (Newton's method stays at a = 0)
    assert res.saddle == saddle and res.converged == (saddle == 0)
    assert abs(res.w[0]) == pytest.approx(0.0 if saddle else 1.0, abs=1e-6)
    assert abs(res.w[1]) <= 1e-6


def test_compiled_iterations_take_the_same_steps_as_casadis_virtual_machine(short_move):
    solver, nominal = short_move
    initial = {"x": [0.05], "v": [0.1]}
    vm = InteriorSolver(solver.problem, REPLAN).attempt(guess=nominal, initial=initial)
    path = InteriorSolver(solver.problem, REPLAN, Interior(interior_compile=True))
    path.prepare(initial)  # waits for gcc
    native = path.attempt(guess=nominal, initial=initial)
    assert native.stats["interior_compiled"] and not vm.stats["interior_compiled"]
    assert native.success and native.stats["iterations"] == vm.stats["iterations"]
    assert np.abs(native.w - vm.w).max() <= 1e-12
    assert np.abs(native.lam_g - vm.lam_g).max() <= 1e-9


def test_compiling_without_gcc_is_refused_and_a_failed_compile_keeps_the_virtual_machine(
    short_move, monkeypatch
):
    solver, nominal = short_move
    initial = {"x": [0.02], "v": [0.05]}
    with monkeypatch.context() as m:
        m.setattr(compiled.shutil, "which", lambda name: None)
        with pytest.raises(compiled.CompileError, match="gcc"):
            InteriorSolver(solver.problem, REPLAN, Interior(interior_compile=True)).prepare()
    monkeypatch.setattr(compiled, "FLAGS", ("-fPIC", "-shared", "--no-such-flag"))
    monkeypatch.setattr(compiled, "_DONE", {})  # not the library the test before compiled
    path = InteriorSolver(solver.problem, REPLAN, Interior(interior_compile=True))
    with pytest.warns(UserWarning, match="gcc failed.*virtual machine"):
        path.prepare(initial)
    plan = path.attempt(guess=nominal, initial=initial)
    assert plan.success and not plan.stats["interior_compiled"]
