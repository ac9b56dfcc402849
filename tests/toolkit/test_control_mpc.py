"""Receding-horizon re-planning against a cart-pole whose masses differ from the planner's."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from toolkit.control.mpc import HorizonRequest, RecedingHorizon, plan_controls
from toolkit.control.replanning import Deadline, Replanning, ReplanReason
from toolkit.errors import ProblemError
from toolkit.solve import SolveOptions, Solver

T_END, PERIOD = 3.3, 0.033


@pytest.fixture(scope="module")
def real_system(cartpole):
    """ẋ(x, u) of the "real" cart-pole: pole 20 % heavier, cart 10 % lighter than planned."""
    par = cartpole.Params()
    true = dataclasses.replace(par, mp=1.2 * par.mp, mc=0.9 * par.mc)
    return lambda x, u: cartpole.f(x, u, true)


def simulate(f, policy, dt=0.002):
    """RK4 at dt; the policy is called every control period with (t, x, period index)."""
    x = np.zeros(4)
    per = int(round(PERIOD / dt))
    u = 0.0
    for i in range(int(round(T_END / dt))):
        if i % per == 0:
            u = policy(i * dt, x.copy(), i // per)
        k1 = f(x, u)
        k2 = f(x + dt / 2 * k1, u)
        k3 = f(x + dt / 2 * k2, u)
        k4 = f(x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@pytest.fixture(scope="module")
def nominal(cartpole):
    solver = Solver(cartpole.swing_up(N=100, dt=PERIOD))
    plan = solver.solve()
    assert plan.success
    return solver, plan


def run_closed_loop(cartpole, f, nominal_plan, every=3, options=None, N=50, replan_solver="ipopt"):
    def shrinking_problem():
        return cartpole.swing_up(N=N, dt=T_END / N, horizon_constant=True)

    def builder(t, state):
        return HorizonRequest(
            key="shrink",
            problem=shrinking_problem,
            initial=state,
            constants={"H": max(T_END - t, 0.3)},
        )

    replanning = Replanning(solve_options=options or SolveOptions(), replan_solver=replan_solver)
    rh = RecedingHorizon(builder, replanning, control_names=["u"])
    rh.set_plan(nominal_plan, 0.0)

    def policy(t, x, k):
        if k % every == 0 and T_END - t > 0.3:
            rh.replan(t, {"q": x[:2], "v": x[2:]})
        return float(rh.control(t)["u"][0])

    return simulate(f, policy), rh


def upright_error(x):
    return abs(x[1] - np.pi) + abs(x[0])


def test_re_planning_reaches_upright_where_open_loop_falls(cartpole, real_system, nominal):
    _, plan = nominal
    x_ol = simulate(real_system, lambda t, x, k: float(plan_controls(plan, t)["u"][0]))
    x_cl, rh = run_closed_loop(cartpole, real_system, plan)
    assert upright_error(x_ol) > 1.0, x_ol
    assert upright_error(x_cl) < 0.1, x_cl
    s = rh.summary()
    assert s["replans"] >= 25 and s["fallbacks"] == 0


def test_re_planning_on_the_interior_point_path_reaches_upright_as_with_ipopt(
    cartpole, real_system, nominal
):
    _, plan = nominal
    opts = SolveOptions(warm_start_duals=True)
    x_ipopt, _ = run_closed_loop(cartpole, real_system, plan, options=opts)
    x_end, rh = run_closed_loop(cartpole, real_system, plan, options=opts, replan_solver="interior")
    summary = rh.summary()
    assert summary["replan_solver"] == "interior"
    assert summary["realtime_solved"] >= 0.8 * summary["replans"]
    assert upright_error(x_end) < 0.05 and upright_error(x_ipopt) < 0.05


def test_failed_re_plans_fall_back_to_the_previous_plan(cartpole, real_system, nominal):
    _, plan = nominal
    one_iteration = SolveOptions(ipopt={"max_iter": 1})  # every re-plan stops unconverged
    x, rh = run_closed_loop(cartpole, real_system, plan, options=one_iteration)
    s = rh.summary()
    assert s["replans"] >= 25
    assert s["fallbacks"] == s["replans"] == s["failed_solves"]
    assert all(r.reason is ReplanReason.FAILED and not r.reason.missed_deadline for r in rh.records)
    # the run went on with the nominal controls: same as open loop
    x_ol = simulate(real_system, lambda t, xx, k: float(plan_controls(plan, t)["u"][0]))
    np.testing.assert_allclose(x, x_ol, atol=1e-9)


def test_closed_loop_is_deterministic(cartpole, real_system, nominal):
    _, plan = nominal
    a, rha = run_closed_loop(cartpole, real_system, plan, every=6)
    b, rhb = run_closed_loop(cartpole, real_system, plan, every=6)
    np.testing.assert_array_equal(a, b)
    assert [r.iterations for r in rha.records] == [r.iterations for r in rhb.records]


def test_controls_are_held_piecewise_constant_between_nodes(nominal):
    _, plan = nominal
    u, t = plan.u("u")[:, 0], plan.t()
    assert plan_controls(plan, -1.0)["u"][0] == u[0]
    assert plan_controls(plan, 0.5 * (t[3] + t[4]))["u"][0] == u[3]
    assert plan_controls(plan, t[-1] + 1.0)["u"][0] == u[-1]


def shrinking(cartpole, plan, warm_start, N=20):
    """A shrinking-horizon swing-up re-planner warm started so, its builder and a rest state."""

    def builder(t, state):
        prob = lambda: cartpole.swing_up(N=N, dt=T_END / N, horizon_constant=True)  # noqa: E731
        return HorizonRequest("shrink", prob, state, constants={"H": T_END - t})

    rh = RecedingHorizon(builder, Replanning(warm_start=warm_start))
    rh.set_plan(plan, 0.0)
    return rh, builder, {"q": np.zeros(2), "v": np.zeros(2)}


def test_a_re_plan_warm_starts_from_the_previous_solution_as_it_is_or_shifted(cartpole, nominal):
    _, plan = nominal
    N = 20
    rh, builder, state = shrinking(cartpole, plan, "previous", N)
    first = rh.replan(0.0, state)  # from the nominal's grid: interpolated
    assert first.status == "solved"
    solved, solver = rh.warm[0], rh.solvers["shrink"]
    assert rh._shifted_guess(solver, builder(0.03, state), 0.03) is solved
    second = rh.replan(0.03, state)
    assert second.status == "solved" and second.iterations < first.iterations
    # after a failed solve the last success is older than the last solve: shifted
    rh._last_solve_t = 0.06
    guess = rh._shifted_guess(solver, builder(0.09, state), 0.09)
    assert isinstance(guess, dict) and guess["q"].shape == (N + 1, 2)
    shifted = RecedingHorizon(builder)  # the default interpolates
    shifted.set_plan(solved, 0.0, key="shrink")
    assert isinstance(shifted._shifted_guess(solver, builder(0.03, state), 0.03), dict)


def test_a_nearest_warm_start_moves_the_plan_in_time_with_rows_of_the_last_solution(
    cartpole, nominal
):
    _, plan = nominal
    N = 20
    rh, builder, state = shrinking(cartpole, plan, "nearest", N)
    assert rh.replan(0.0, state).status == "solved"
    solved, solver = rh.warm[0], rh.solvers["shrink"]
    t = 0.4
    guess = rh._shifted_guess(solver, builder(t, state), t)
    old_t, old_q = solved.t(), solved.x("q")
    new_t = t + np.linspace(0.0, T_END - t, N + 1)
    nearest = np.abs(new_t[:, None] - old_t[None, :]).argmin(axis=1)
    np.testing.assert_array_equal(guess["q"][1:], old_q[nearest[1:]])  # whole old nodes
    np.testing.assert_array_equal(guess["q"][0], state["q"])  # the measured start
    assert nearest[1] > 1  # moved on in time (not the last solution as it is)
    interp = RecedingHorizon(builder)
    interp.set_plan(solved, 0.0, key="shrink")
    shifted = interp._shifted_guess(solver, builder(t, state), t)
    assert np.max(np.abs(shifted["q"][1:] - guess["q"][1:])) > 1e-3


def test_a_non_positive_budget_and_a_missing_plan_are_refused():
    with pytest.raises(ProblemError, match="warm_start"):
        Replanning(warm_start="extrapolated")
    with pytest.raises(ProblemError, match="time_budget_s"):
        Deadline(time_budget_s=0.0)
    with pytest.raises(ProblemError, match="no plan"):
        RecedingHorizon(lambda t, s: None).control(0.0)


def test_a_budget_bounds_each_ipopt_call_and_a_slow_re_plan_is_not_followed(
    cartpole, nominal, monkeypatch
):
    import toolkit.control.mpc as mpc

    _, plan = nominal

    def builder(t, state):
        return HorizonRequest("shrink", lambda: cartpole.swing_up(N=20, dt=T_END / 20), state)

    rh = RecedingHorizon(builder, Replanning(deadline=Deadline(0.5)), control_names=["u"])
    rh.set_plan(plan, 0.0)
    clock = iter(np.arange(0.0, 100.0, 1.0))  # every reading 1 s later: each re-plan "takes" 1 s
    monkeypatch.setattr(mpc, "time", SimpleNamespace(perf_counter=lambda: float(next(clock))))
    rec = rh.replan(0.0, {"q": np.zeros(2), "v": np.zeros(2)})
    assert rh.solvers["shrink"].options.ipopt["max_wall_time"] == pytest.approx(0.35)
    assert rec.status == "solved" and rec.fallback and rec.reason is ReplanReason.OVER_BUDGET
    assert rec.reason.missed_deadline
    assert rh.ipopt_options()[0]["cold"]["max_wall_time"] == pytest.approx(0.35)
    assert rh.plan is plan  # the nominal plan is still followed
