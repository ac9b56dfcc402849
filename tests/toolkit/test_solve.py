"""Solving: warm starts, determinism, changing constants and initial values, Ipopt errors."""

import numpy as np
import pytest

from toolkit.complementarity import Homotopy
from toolkit.errors import ToolkitError
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.solve import SolveOptions, Solver, solve


@pytest.mark.parametrize("duals", [False, True])
def test_warm_start_from_a_plan_converges_in_fewer_iterations_and_same_result(cartpole, duals):
    solver = Solver(cartpole.swing_up(), SolveOptions(warm_start_duals=duals))
    cold = solver.solve()
    warm = solver.solve(guess=cold)
    assert warm.success and warm.stats["iterations"] < cold.stats["iterations"] / 3
    np.testing.assert_allclose(warm.x("q"), cold.x("q"), atol=1e-5)


def test_same_inputs_give_the_same_plan(di):
    a, b = solve(di()), solve(di())
    np.testing.assert_array_equal(a.w, b.w)


def test_constants_and_initial_values_change_between_solves_without_rebuilding():
    prob = Problem("goal")
    x = prob.state("x", 1, initial=0.0)
    u = prob.control("u", 1, lb=-5, ub=5)
    goal = prob.constant("goal", 1, value=1.0)
    ph = prob.phase("go", N=20, duration=1.0)
    ph.ode(x, u)
    ph.running_cost(u**2)
    prob.terminal(x - goal, 0.0)
    solver = Solver(prob)
    assert solver.solve().x("x")[-1, 0] == pytest.approx(1.0)
    assert solver.solve(constants={"goal": -2.0}).x("x")[-1, 0] == pytest.approx(-2.0)
    assert solver.solve(initial={"x": 0.5}).x("x")[0, 0] == pytest.approx(0.5)


def test_an_unknown_ipopt_option_is_reported(di):
    with pytest.raises(ToolkitError, match="option"):
        solve(di(), SolveOptions(ipopt={"no_such_option": 1}))


def test_the_reported_objective_and_defects_match_the_plan_itself(di):
    plan = solve(di(N=50))
    assert plan.success
    h = plan.durations["move"] / 50
    assert plan.stats["objective"] == pytest.approx(h * np.sum(plan.u("u") ** 2), rel=1e-12)
    x, v, u = plan.x("x")[:, 0], plan.x("v")[:, 0], plan.u("u")[:, 0]
    defect = max(np.abs(np.diff(x) - h * v[1:]).max(), np.abs(np.diff(v) - h * u).max())
    assert defect < 1e-8 and plan.stats["max_dynamics_defect"] < 1e-8
    assert plan.stats["n_variables"] == 51 * 2 + 50 and plan.stats["homotopy_steps"] == 0


def test_an_infeasible_problem_returns_a_plan_that_says_so():
    prob = Problem("too_far")
    x = prob.state("x", 1, initial=0.0)
    u = prob.control("u", 1, lb=-1, ub=1)
    ph = prob.phase("go", N=10, duration=1.0)
    ph.ode(x, u)
    prob.final_state(x, 5.0)  # needs |u| = 5
    plan = solve(prob)
    assert not plan.success and plan.status in ("infeasible", "restoration_failed")
    assert plan.x("x").shape == (11, 1)


def test_a_time_budget_that_is_already_spent_stops_the_homotopy(cartpole):
    solver = Solver(cartpole.soft_walls(N=20), SolveOptions(homotopy=Homotopy(delta0=1.0)))
    plan = solver.solve(time_budget_s=0.0)
    assert plan.status == "time_limit" and plan.stats["homotopy_steps"] == 1


#: Ipopt tolerances loose enough to stop at the first iterate ("acceptable" at once).
LOOSE = {
    "acceptable_iter": 1,
    "acceptable_tol": 1e10,
    "acceptable_constr_viol_tol": 1.0,
    "acceptable_dual_inf_tol": 1e10,
    "acceptable_compl_inf_tol": 1e10,
    "acceptable_obj_change_tol": 1e20,
}


def test_a_plan_stopped_at_an_acceptable_level_with_a_large_defect_is_not_success(cartpole):
    plan = solve(cartpole.swing_up(), SolveOptions(ipopt=LOOSE))
    st = plan.stats
    assert st["ipopt_statuses"] == ["Solved_To_Acceptable_Level"] and st["iterations"] <= 2
    assert st["max_dynamics_defect"] > 1e-2  # far from the dynamics
    assert plan.status == "acceptable" and not plan.success
    assert not st["audit"]["passed"] and not st["audit"]["checks"]["feasibility"]


def test_an_acceptable_level_that_passes_the_audit_is_solved_and_says_so(di):
    # tol 1e-14 is out of reach; the acceptable level 1e-6 is met at a feasible point
    opts = SolveOptions(ipopt={"tol": 1e-14, "acceptable_tol": 1e-6, "acceptable_iter": 1})
    plan = solve(di(), opts)
    st = plan.stats
    assert st["ipopt_status"] == "Solved_To_Acceptable_Level"
    assert plan.success and st["audit"]["acceptable_passed_audit"]
    assert st["max_dynamics_defect"] <= st["audit"]["feasibility_tol"]


def test_the_raw_ipopt_statuses_of_every_step_survive_save_and_load(cartpole, tmp_path):
    # N = 20 (0.66 s) is too short a swing-up: the first step (δ = 1) solves, later ones fail
    plan = Solver(cartpole.soft_walls(N=20), SolveOptions(homotopy=Homotopy(delta0=1.0))).solve()
    raw = plan.stats["ipopt_statuses"]
    assert len(raw) == plan.stats["homotopy_steps"] == len(plan.stats["homotopy_log"]) > 1
    assert raw[0] == "Solve_Succeeded" and raw[-1] == "Infeasible_Problem_Detected"
    assert plan.status == "infeasible" and not plan.success
    back = Plan.load(plan.save(tmp_path / "walls.npz"))
    assert back.stats["ipopt_statuses"] == raw and back.stats["audit"] == plan.stats["audit"]
    assert [e["ipopt_status"] for e in back.stats["homotopy_log"]] == raw
