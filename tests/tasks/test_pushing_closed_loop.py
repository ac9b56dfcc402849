"""Closed-loop pushing in MuJoCo, without wall-time budgets: re-planning beats open loop."""

import numpy as np
import pytest

from tasks.pushing.closed_loop import (
    contact_coordinate,
    mpc_solve_options,
    run_closed_loop,
)
from tasks.pushing.closed_loop_options import ReplanGrid, closed_loop_defaults
from tasks.pushing.geometry import face
from tasks.pushing.model import load_model
from tasks.pushing.reference import pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.scenarios import scenario
from tasks.pushing.solve import plan
from toolkit.control import ReplanReason
from toolkit.errors import ProblemError

UNTIMED = closed_loop_defaults().changed(time_budget_s=None)


def nominal(name, **overrides):
    task = scenario(name, **overrides)
    model = load_model(task)
    p = plan(task, model)
    assert p.success, p.summary()
    return task, model, p


@pytest.fixture(scope="module")
def corridor():
    return nominal("corridor")


@pytest.fixture(scope="module")
def corridor_untimed(corridor):
    task, model, p = corridor
    return run_closed_loop(task, model, p, UNTIMED)


FIXED_GRID = UNTIMED.changed(fewest_intervals=30)
"""Every re-plan on 30 intervals (no coarsening as the horizon shrinks)."""


@pytest.fixture(scope="module")
def corridor_fixed_grid(corridor):
    task, model, p = corridor
    return run_closed_loop(task, model, p, FIXED_GRID)


def test_closed_loop_beats_open_loop_on_the_rotating_corridor_push(corridor, corridor_untimed):
    task, model, p = corridor
    _, open_loop = replay(model, pusher_reference(p, task, model.params))
    _, closed, ctrl = corridor_untimed
    assert (
        open_loop["final_position_error_m"] > 0.05
        or np.degrees(open_loop["final_heading_error_rad"]) > 10
    )
    assert closed["final_position_error_m"] <= 0.01
    assert np.degrees(closed["final_heading_error_rad"]) <= 3.0
    assert closed["max_penetration_m"] == 0.0
    assert closed["replans"] >= 80 and closed["control_rate_hz"] == 10.0
    assert closed["fallbacks"] == 0
    iters = [r.iterations for r in ctrl.records if r.status == "solved"]
    assert np.median(iters) < 30  # warm starts: a median 13 Ipopt iterations per re-plan


def test_without_a_budget_every_corridor_replan_converges(corridor_untimed):
    _, closed, ctrl = corridor_untimed
    assert closed["fallbacks"] == 0, [(r.t, r.status) for r in ctrl.records if r.fallback]
    assert all(r.status == "solved" for r in ctrl.records)


def test_re_plans_from_the_previous_solution_cost_less_than_from_it_interpolated(
    corridor, corridor_fixed_grid
):
    """Interpolating the last plan onto the new grid breaks its complementarity."""
    task, model, p = corridor
    _, closed, ctrl = corridor_fixed_grid
    _, shifted, _ = run_closed_loop(task, model, p, FIXED_GRID.changed(warm_start="shifted"))
    # measured 1836 against 1990 iterations without MUMPS's scaling (below 0.9x with it)
    assert closed["replan_iterations_total"] < 0.95 * shifted["replan_iterations_total"]
    assert closed["replan_iterations_median"] < shifted["replan_iterations_median"]
    assert shifted["final_position_error_m"] <= 0.01  # both land; one costs less
    assert closed["warm_start"] == "previous" and shifted["warm_start"] == "shifted"
    with pytest.raises(ProblemError, match="warm_start"):
        closed_loop_defaults().changed(warm_start="extrapolated")


def test_the_report_records_the_options_every_re_plan_ipopt_instance_ran_with(corridor_untimed):
    _, closed, ctrl = corridor_untimed
    (sets,) = [closed["replan_ipopt_options"]]
    assert sets == ctrl.ipopt_options() and len(sets) == 1  # one option set for every level
    cold, warm = sets[0]["cold"], sets[0]["warm"]
    assert "max_wall_time" not in cold  # untimed
    assert warm["warm_start_init_point"] == "yes" and "warm_start_init_point" not in cold
    assert warm["max_iter"] == cold["max_iter"] == 200
    timed = closed_loop_defaults()
    wall = timed.replanning.solver_options().ipopt["max_wall_time"]
    assert wall == pytest.approx(timed.deadline.ipopt_wall_limit_s)


def test_re_plans_coarsen_as_the_horizon_shrinks_and_cost_less_for_the_same_landing(
    corridor_untimed, corridor_fixed_grid
):
    """Measured on the clean corridor: 1437 iterations in all instead of 1874, 0.18 cm."""
    _, coarse, ctrl = corridor_untimed
    _, fixed, _ = corridor_fixed_grid
    assert coarse["horizon_intervals"] == 30 and coarse["fewest_intervals"] == 10
    assert fixed["fewest_intervals"] == 30
    # intervals of at most 0.2 s: 30 while the horizon is longer than 6 s, then fewer
    assert [ctrl.intervals(ctrl.t_end - h) for h in (9.0, 6.0, 4.0, 3.0, 2.0, 0.5)] == [
        30, 30, 20, 15, 10, 10
    ]  # fmt: skip
    assert set(ctrl.rh.solvers) == {(0, 10), (0, 15), (0, 20), (0, 30)}  # built before
    assert coarse["replan_iterations_total"] < 0.9 * fixed["replan_iterations_total"]
    assert coarse["final_position_error_m"] <= 0.01 and coarse["max_penetration_m"] == 0.0
    assert fixed["final_position_error_m"] <= 0.01
    with pytest.raises(ProblemError, match="fewest_intervals"):
        ReplanGrid(N=20, fewest_intervals=25)
    with pytest.raises(ProblemError, match="coarsest_interval_s"):
        closed_loop_defaults().changed(coarsest_interval_s=0.0)
    with pytest.raises(ProblemError, match="no field"):
        closed_loop_defaults().changed(friction_scale=0.8)  # the world's, not the controller's


def test_failed_replans_fall_back_to_the_plan_being_followed_and_the_run_goes_on(corridor):
    task, model, p = corridor
    failing = mpc_solve_options().with_ipopt(max_iter=1)
    opts = UNTIMED.changed(solve_options=failing)
    rollout, report, ctrl = run_closed_loop(task, model, p, opts)
    assert report["replans"] >= 80
    assert report["fallbacks"] == report["replans"]
    assert all(r.fallback and r.reason is ReplanReason.FAILED for r in ctrl.records)
    assert rollout.t[-1] >= p.duration  # the rollout ran to the end on the nominal plan
    ol_rollout, open_loop = replay(model, pusher_reference(p, task, model.params))
    np.testing.assert_allclose(rollout.slider_pose, ol_rollout.slider_pose, atol=1e-9)
    assert report["final_position_error_m"] == pytest.approx(
        open_loop["final_position_error_m"], abs=1e-9
    )


def test_the_closed_loop_is_deterministic_without_a_wall_time_budget():
    task, model, p = nominal("slipping", N=40)
    opts = UNTIMED.changed(replan_period=0.5)
    a, ra, _ = run_closed_loop(task, model, p, opts)
    b, rb, _ = run_closed_loop(task, model, p, opts)
    np.testing.assert_array_equal(a.slider_pose, b.slider_pose)
    assert ra["final_position_error_m"] == rb["final_position_error_m"]


def test_contact_coordinate_inverts_the_planned_pusher_position(corridor):
    task, model, p = corridor
    par = model.params
    ref = pusher_reference(p, task, par)
    s_plan = p.x("x")[:, 3]
    for k in (0, 37, 100):
        s = contact_coordinate(ref.slider_pose[k], ref.pusher_xy[k], "left", par)
        assert s == pytest.approx(s_plan[k], abs=1e-9)
    fc = face("top", par)
    pose = np.array([0.1, -0.2, 0.7])
    c, sn = np.cos(0.7), np.sin(0.7)
    local = fc.center + 0.01 * fc.t - par.pusher_radius * fc.n
    world = pose[:2] + np.array([[c, -sn], [sn, c]]) @ local
    assert contact_coordinate(pose, world, "top", par) == pytest.approx(0.01, abs=1e-12)


@pytest.mark.slow
def test_the_mode_sequence_closes_the_loop_across_its_face_change():
    task, model, p = nominal("mode_sequence")
    _, rep, _ = run_closed_loop(task, model, p, UNTIMED)
    assert rep["final_position_error_m"] <= 0.02
    assert np.degrees(rep["final_heading_error_rad"]) <= 5.0


@pytest.mark.slow
@pytest.mark.parametrize(
    "mu, mass", [(1.2, 1.0), (0.8, 1.0), (1.0, 1.2), (1.0, 0.8), (1.2, 1.2), (0.8, 0.8)]
)
def test_corridor_survives_plus_minus_20_percent_friction_and_mass(corridor, mu, mass):
    import mujoco

    task, nominal_model, p = corridor
    model = load_model(task, mu_ground=nominal_model.params.mu_ground * mu)
    body = mujoco.mj_name2id(model.model, mujoco.mjtObj.mjOBJ_BODY, "slider")
    model.model.body_mass[body] *= mass
    model.model.body_inertia[body] *= mass
    _, rep, _ = run_closed_loop(task, model, p, UNTIMED, params=nominal_model.params)
    assert rep["final_position_error_m"] <= 0.02
    assert np.degrees(rep["final_heading_error_rad"]) <= 5.0
    assert rep["max_penetration_m"] == 0.0
