"""Hard deadlines of RecedingHorizon: a late solve never delays a command; it is used from the
tick it would have been ready, or dropped, and the counts say so."""

import numpy as np
import pytest

from toolkit.control.mpc import HorizonRequest, RecedingHorizon, SolveTimeClock
from toolkit.control.replanning import Deadline, Replanning
from toolkit.errors import ProblemError
from toolkit.solve import Solver

T_END, BUDGET = 3.3, 5.0
STATE = {"q": np.zeros(2), "v": np.zeros(2)}


@pytest.fixture(scope="module")
def nominal(cartpole):
    plan = Solver(cartpole.swing_up(N=100, dt=0.033)).solve()
    assert plan.success
    return plan


def horizon(cartpole, nominal, wall, **kw):
    def builder(t, state):
        return HorizonRequest("shrink", lambda: cartpole.swing_up(N=20, dt=T_END / 20), state)

    deadline = Deadline(time_budget_s=BUDGET, clock=SolveTimeClock(wall), **kw)
    rh = RecedingHorizon(builder, Replanning(deadline=deadline))
    rh.set_plan(nominal, 0.0)
    return rh


def test_a_late_solve_is_followed_from_the_first_tick_after_it_would_have_finished(
    cartpole, nominal
):
    rh = horizon(cartpole, nominal, BUDGET + 0.05, late_policy="next_period")
    rec = rh.replan(0.0, STATE)
    assert rec.status == "solved" and rec.deadline_miss and rec.fallback
    assert rec.overrun_s == pytest.approx(0.05) and rec.available_t == pytest.approx(0.05)
    assert rh.plan is nominal  # the command at the deadline comes from the plan held
    assert not rh.adopt_late(0.04)
    assert rh.adopt_late(0.06)
    assert rh.plan is not nominal and rh.plan_t0 == 0.0  # on its own clock
    assert rh.plan_ready_t == pytest.approx(0.06) and rec.ready_t == pytest.approx(0.06)
    s = rh.summary()
    assert (s["deadline_misses"], s["late_plans_used"], s["late_plans_dropped"]) == (1, 1, 0)


def test_a_late_solve_is_dropped_once_a_newer_plan_is_followed_or_by_policy(cartpole, nominal):
    rh = horizon(cartpole, nominal, BUDGET + 0.5, late_policy="next_period")
    first = rh.replan(0.0, STATE)  # available at 0.5 s
    rh.deadline.clock.wall = BUDGET + 0.05
    second = rh.replan(0.1, STATE)  # available at 0.15 s
    assert rh.adopt_late(0.2) and rh.plan_t0 == 0.1
    assert not rh.adopt_late(0.55)  # the first is older than the plan followed: dropped
    assert first.ready_t is None and second.ready_t == pytest.approx(0.2)
    assert rh.summary()["late_plans_dropped"] == 1
    dropping = horizon(cartpole, nominal, BUDGET + 0.05, late_policy="drop")
    dropping.replan(0.0, STATE)
    assert not dropping.adopt_late(1.0) and dropping.plan is nominal


def test_a_solve_within_its_budget_is_followed_at_its_deadline(cartpole, nominal):
    rh = horizon(cartpole, nominal, BUDGET - 0.01, late_policy="next_period")
    rec = rh.replan(0.0, STATE)
    assert not rec.deadline_miss and not rec.fallback and rec.ready_t == 0.0
    assert rh.plan is not nominal and rh.plan_ready_t == 0.0


def test_a_negative_late_window_and_an_unknown_policy_are_refused():
    with pytest.raises(ProblemError, match="late_policy"):
        Deadline(late_policy="wait")
    with pytest.raises(ProblemError, match="late_window_s"):
        Deadline(late_window_s=-1.0)
    with pytest.raises(ProblemError, match="replanning"):
        RecedingHorizon(lambda t, s: None, Deadline())


def test_the_solve_time_clock_reads_wall_seconds_apart_per_solve_and_refuses_a_bad_wall():
    clock = SolveTimeClock(0.25)
    readings = [clock() for _ in range(6)]
    assert np.allclose(np.diff(readings)[::2], 0.25) and np.all(np.diff(readings) > 0)
    with pytest.raises(ProblemError, match="wall"):
        SolveTimeClock(-1.0)
