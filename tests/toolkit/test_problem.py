"""Problem statements: phases, free durations, Radau order, warm starts, bad statements."""

import casadi as ca
import numpy as np
import pytest

from toolkit.complementarity import Homotopy, Pair, Side
from toolkit.errors import ProblemError, ShapeError, SolverOptionError, ToolkitError
from toolkit.problem import Problem
from toolkit.solve import SolveOptions, Solver, solve


def double_integrator(N=40, duration=2.0, scheme="implicit_euler"):
    prob = Problem("di")
    x = prob.state("x", 1, initial=0.0)
    v = prob.state("v", 1, initial=0.0)
    u = prob.control("u", 1, lb=-2, ub=2)
    ph = prob.phase("move", N=N, duration=duration, scheme=scheme)
    ph.ode(x, v)
    ph.ode(v, u)
    ph.running_cost(u**2)
    prob.final_state(x, 1.0)
    prob.final_state(v, 0.0)
    return prob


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


def test_radau_and_implicit_euler_agree_on_the_double_integrator():
    a = solve(double_integrator(N=60))
    b = solve(double_integrator(N=20, scheme="radau3"))
    assert a.success and b.success
    assert abs(a.stats["objective"] - b.stats["objective"]) / b.stats["objective"] < 0.05
    # optimum with piecewise-constant u on N intervals: 12 D^2 / T^3 · N^2 / (N^2 - 1)
    assert b.stats["objective"] == pytest.approx(12.0 / 8.0 * 400 / 399, rel=1e-8)


@pytest.mark.parametrize("duals", [False, True])
def test_warm_start_from_a_plan_converges_in_fewer_iterations_and_same_result(cartpole, duals):
    solver = Solver(cartpole.swing_up(), SolveOptions(warm_start_duals=duals))
    cold = solver.solve()
    warm = solver.solve(guess=cold)
    assert warm.success and warm.stats["iterations"] < cold.stats["iterations"] / 3
    np.testing.assert_allclose(warm.x("q"), cold.x("q"), atol=1e-5)


def test_same_inputs_give_the_same_plan():
    a, b = solve(double_integrator()), solve(double_integrator())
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


@pytest.mark.parametrize(
    "build, exc, words",
    [
        (lambda p: p.state("x", 2, initial=[0, 0, 0]), ShapeError, "initial"),
        (lambda p: p.state("x", 2, guess=[0, np.nan]), ProblemError, "NaN"),
        (lambda p: p.state("x", 1, lb=1, ub=0), ProblemError, "lower bound"),
        (lambda p: p.phase("a", N=0, duration=1.0), ProblemError, "N must"),
        (lambda p: p.phase("a", N=10, duration=-1.0), ProblemError, "positive"),
        (lambda p: p.phase("a", N=10, duration=1.0, scheme="rk4"), ProblemError, "scheme"),
    ],
)
def test_bad_declarations_raise_errors_that_name_the_problem(build, exc, words):
    with pytest.raises(exc, match=words):
        build(Problem("bad"))


def test_a_pair_naming_an_unbounded_variable_is_refused():
    prob = Problem("bad_pair")
    prob.algebraic("lam", 1, lb=0.0)
    prob.algebraic("free", 1)
    ph = prob.phase("run", N=5, duration=1.0)
    with pytest.raises(ProblemError, match="'free'.*no finite lower bound"):
        ph.complementarity(("lam", "lower"), ("free", "lower"))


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


@pytest.mark.parametrize("ls", ["pardiso", "ma27", "superlu"])
def test_unusable_linear_solvers_are_refused(ls):
    with pytest.raises(SolverOptionError, match=ls):
        SolveOptions(ipopt={"linear_solver": ls})


def test_unknown_reformulation_and_bad_homotopy_are_refused():
    with pytest.raises(SolverOptionError, match="reformulation"):
        SolveOptions(reformulation="smoothing")
    with pytest.raises(SolverOptionError, match="factor"):
        Homotopy(factor=2.0)


def test_an_unknown_ipopt_option_is_reported():
    with pytest.raises(ToolkitError, match="option"):
        solve(double_integrator(), SolveOptions(ipopt={"no_such_option": 1}))


def test_nan_in_a_guess_dict_is_refused():
    with pytest.raises(ProblemError, match="NaN"):
        solve(double_integrator(), guess={"x": np.full((41, 1), np.nan)})


def test_homotopy_schedule_defaults():
    h = Homotopy()
    d = h.deltas()
    assert d[0] == 1.0 and d[-1] == pytest.approx(1e-8) and len(d) == 9
    assert h.extension()[-1] == pytest.approx(1e-12)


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
