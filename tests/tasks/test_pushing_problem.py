"""Pushing problem and planning: physics of the plan, refusals, staged min-time, mode sequence."""

import numpy as np
import pytest

from tasks.pushing.geometry import face, square
from tasks.pushing.limit_surface import limit_surface_twist
from tasks.pushing.model import PushingScene, load_model
from tasks.pushing.problem import V_REF, build, build_problem
from tasks.pushing.reference import pusher_reference
from tasks.pushing.scenarios import random_tasks, scenario
from tasks.pushing.solve import plan
from toolkit.errors import InfeasibleError, ProblemError
from toolkit.task import TaskProblem


def test_built_problem_solves_and_its_plan_obeys_quasi_static_pushing_and_coulomb_friction():
    task = scenario("slipping", N=60)
    model = load_model(task)
    tp = build(task, model)
    assert isinstance(tp, TaskProblem)
    p = tp.solve()
    assert p.success, p.status
    assert p.stats["max_complementarity_residual"] <= 1e-6
    np.testing.assert_allclose(p.x("x")[-1, :3], task.goal, atol=1e-6)
    # recompute the implicit-Euler rates from the plan with numpy: slider twist from the
    # contact force (limit surface, force scale V_REF / f_max), contact rolling and slipping
    par, fc = model.params, face("left", model.params)
    x, t = p.x("x"), p.t()
    fn, ft = p.u("fn")[:, 0], p.u("ft")[:, 0]
    dsp, dsm = p.y("dsp")[:, 0], p.y("dsm")[:, 0]
    s, th = x[1:, 3], x[1:, 2]
    f = fn[:, None] * fc.n + ft[:, None] * fc.t
    tw = V_REF / par.f_max * limit_surface_twist(fc.center + s[:, None] * fc.t, f, par.c)
    rates = np.column_stack([
        np.cos(th) * tw[:, 0] - np.sin(th) * tw[:, 1],
        np.sin(th) * tw[:, 0] + np.cos(th) * tw[:, 1],
        tw[:, 2],
        par.pusher_radius * tw[:, 2] + dsp - dsm,
    ])  # fmt: skip
    np.testing.assert_allclose(np.diff(x, axis=0) / np.diff(t)[:, None], rates, atol=1e-7)
    # Coulomb: inside the cone while sticking, on its edge while the contact slips
    mu = par.mu_pusher
    assert np.all(np.abs(ft) <= mu * fn + 1e-7)
    slips = dsp + dsm > 1e-6
    assert slips.any()
    np.testing.assert_allclose(np.abs(ft[slips]), mu * fn[slips], atol=1e-6)


def test_goal_inside_an_obstacle_or_obstacle_on_the_start_is_refused():
    par = PushingScene().params
    with pytest.raises(InfeasibleError, match="goal"):
        build_problem(scenario("corridor", goal=(0.5, 0.62, 0.0)), par)
    with pytest.raises(InfeasibleError, match="start"):
        build_problem(scenario("straight", obstacles=(square(0.02, 0.0, 0.05),)), par)


def test_inconsistent_settings_are_refused():
    par = PushingScene().params
    with pytest.raises(ProblemError, match="exactly one face"):
        build_problem(scenario("straight", faces=("left", "top")), par)
    with pytest.raises(ProblemError, match="duration bound"):
        build_problem(scenario("mode_sequence", duration_bounds=((1.0, 2.0),)), par)
    with pytest.raises(ProblemError, match="time_dilation"):
        build_problem(scenario("straight"), par, time_dilation=True)
    with pytest.raises(ProblemError, match="unknown face"):
        build_problem(scenario("straight", faces=("front",)), par)


def test_mode_sequence_turns_the_slider_with_both_faces_back_to_its_start():
    task = scenario("mode_sequence")
    p = plan(task, load_model(task))
    assert p.success, p.status
    assert p.stats["attempts"][0] == "dilated"
    assert p.stats["max_complementarity_residual"] <= 1e-6
    for ph in ("left", "top"):
        th = p.x("x", ph)[:, 2]
        turn = th[-1] - th[0]  # clockwise, well inside the per-phase bounds (not pinned)
        assert -0.75 * np.pi + 0.1 < turn < -0.25 * np.pi - 0.1
        assert p.durations[ph] > 0.5
    assert np.allclose(p.x("x")[-1, :3], [0.0, 0.0, -np.pi], atol=1e-6)


def test_minimum_time_push_ends_near_the_speed_limit_not_stretched_by_smoothing():
    task = scenario("min_time")
    model = load_model(task)
    p = plan(task, model)
    assert p.success, p.status
    ref = pusher_reference(p, task, model.params)
    speed = np.linalg.norm(np.diff(ref.pusher_xy, axis=0), axis=1) / np.diff(ref.t)
    assert np.median(speed) > 0.8 * task.v_max  # T is set by the speed limit
    assert p.duration < 20.0
    assert abs(p.x("x")[-1, 2] - 1.5 * np.pi) < 1e-6


def test_first_random_tasks_solve_with_small_residual():
    for t in random_tasks(4, seed=0):
        p = plan(t, load_model(t))
        assert p.success, (t.name, p.status)
        assert p.stats["max_complementarity_residual"] <= 1e-6
        assert np.allclose(p.x("x")[-1, :3], t.goal, atol=1e-6)
