"""Closed-loop pushing as a real cell meets it: noisy, late poses, friction and mass mismatch,
hard deadlines (deterministic runs: no wall-time budget, or a fake clock)."""

import numpy as np
import pytest

from tasks.pushing.closed_loop import run_closed_loop
from tasks.pushing.closed_loop_options import closed_loop_defaults
from tasks.pushing.estimation import Sensing, SliderEstimator
from tasks.pushing.model import load_model
from tasks.pushing.reference import pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.scenarios import scenario
from tasks.pushing.sim import Mismatch, mismatched_scene
from tasks.pushing.solve import plan
from tasks.pushing.validate import run_validation
from toolkit.control.mpc import SolveTimeClock
from toolkit.errors import ModelError, ProblemError

NOISE = (0.002, float(np.radians(1.0)))  # 2 mm per axis, 1 deg
REAL_CELL = closed_loop_defaults().changed(time_budget_s=None, pose_noise=NOISE, latency=0.1)


@pytest.fixture(scope="module")
def corridor():
    task = scenario("corridor")
    model = load_model(task)
    p = plan(task, model)
    assert p.success, p.summary()
    return task, model, p


def test_noisy_late_poses_and_lower_friction_still_land_the_corridor_push(corridor):
    task, model, p = corridor
    rollout, rep, ctrl = run_closed_loop(task, model, p, REAL_CELL, world=Mismatch(0.8))
    assert rep["final_position_error_m"] <= 0.015
    assert np.degrees(rep["final_heading_error_rad"]) <= 4.0
    assert rep["max_penetration_m"] == 0.0
    assert rep["late_commands"] == 0 and rep["deadline_misses"] == 0
    assert rep["commands"] == rollout.commands == len(rollout.t) - 1  # one per 10 ms tick
    # the filter helps: its error is well below the sensor's
    assert rep["estimator"] == "ekf"
    assert rep["estimate_rms_error_m"] < 0.5 * rep["measurement_rms_error_m"]
    assert rep["estimate_rms_heading_error_rad"] < rep["measurement_rms_heading_error_rad"]
    assert rep["pose_noise"] == list(NOISE) and rep["latency_s"] == 0.1
    assert rep["friction_scale"] == 0.8 and rep["mass_scale"] == 1.0
    log = ctrl.estimator.arrays()
    assert np.all(log["covariance"] > 0)  # the filter's covariance is logged at every tick


@pytest.mark.slow
def test_re_plans_that_all_miss_their_deadline_are_used_late_and_no_command_is_late(corridor):
    task, model, p = corridor
    opts = REAL_CELL.changed(time_budget_s=10.0, clock=SolveTimeClock(10.025), replan_period=0.5)
    rollout, rep, ctrl = run_closed_loop(task, model, p, opts)
    assert rep["deadline_misses"] == rep["replans"] >= 15
    solved = [r for r in ctrl.records if r.status == "solved"]
    assert rep["late_plans_used"] == len(solved) >= rep["replans"] - 2
    assert all(r.ready_t == pytest.approx(r.t + 0.03) for r in solved)  # 30 ms after its time
    assert rep["late_commands"] == rollout.late_commands == 0
    assert rep["commands"] == len(rollout.t) - 1
    assert rep["max_penetration_m"] == 0.0
    assert rep["final_position_error_m"] <= 0.02
    assert np.degrees(rep["final_heading_error_rad"]) <= 5.0


@pytest.mark.slow
def test_dropped_late_re_plans_leave_a_command_every_tick_and_keep_out_of_obstacles(corridor):
    task, model, p = corridor
    opts = REAL_CELL.changed(time_budget_s=10.0, clock=SolveTimeClock(20.0), late_policy="drop",
                             replan_period=0.5)  # fmt: skip
    rollout, rep, _ = run_closed_loop(task, model, p, opts)
    assert rep["deadline_misses"] == rep["fallbacks"] == rep["replans"] >= 15
    assert rep["late_plans_used"] == 0 and rep["late_commands"] == 0
    assert rep["commands"] == len(rollout.t) - 1
    assert rep["max_penetration_m"] == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("friction, mass", [(1.2, 1.0), (1.0, 1.2)])
def test_noisy_late_poses_with_more_friction_or_mass_land_the_corridor_push(
    corridor, friction, mass
):
    task, model, p = corridor
    _, rep, _ = run_closed_loop(task, model, p, REAL_CELL, world=Mismatch(friction, mass))
    assert rep["final_position_error_m"] <= 0.015
    assert np.degrees(rep["final_heading_error_rad"]) <= 4.0
    assert rep["max_penetration_m"] == 0.0


def test_the_quasi_static_filter_beats_raw_late_measurements_of_a_mujoco_push(corridor):
    task, model, p = corridor
    rollout, _ = replay(model, pusher_reference(p, task, model.params))
    est = SliderEstimator(model.params, task.start, Sensing(NOISE, latency=0.1, seed=4))
    for t, pose, pusher in zip(rollout.t, rollout.slider_pose, rollout.pusher_xy, strict=True):
        est.step(float(t), pose, pusher)
    rep = est.report()
    assert rep["frames"] == len(rollout.t)
    assert rep["measurement_rms_error_m"] == pytest.approx(np.sqrt(2) * NOISE[0], rel=0.1)
    assert rep["estimate_rms_error_m"] < 0.5 * rep["measurement_rms_error_m"]
    assert rep["estimate_rms_error_m"] < 0.3 * rep["stale_measurement_rms_error_m"]
    assert rep["estimate_rms_heading_error_rad"] < 0.8 * rep["measurement_rms_heading_error_rad"]


def test_a_mismatched_scene_scales_friction_and_mass_and_keeps_the_planner_numbers(corridor):
    task, model, _ = corridor
    par = model.params
    assert mismatched_scene(model, Mismatch()) is model
    other = mismatched_scene(model, Mismatch(friction_scale=0.8, mass_scale=1.2))
    q = other.params
    assert q.mu_ground == pytest.approx(0.8 * par.mu_ground)
    assert q.mu_pusher == pytest.approx(0.8 * par.mu_pusher)
    assert q.mass == pytest.approx(1.2 * par.mass)
    assert q.c == pytest.approx(par.c) and len(other.obstacles) == len(task.obstacles)
    assert model.params.mass == par.mass  # the planner's scene is untouched
    with pytest.raises(ModelError, match="mass_scale"):
        Mismatch(mass_scale=0.0)
    with pytest.raises(ModelError, match="friction_scale"):
        Mismatch(friction_scale=float("nan"))
    with pytest.raises(ProblemError, match="estimator"):
        closed_loop_defaults().changed(estimator="particle")
    with pytest.raises(ProblemError, match="latency"):
        Sensing(latency=-0.1)


def test_the_open_loop_replay_runs_in_the_same_mismatched_physics_as_the_closed_loop(corridor):
    task, model, p = corridor
    world = Mismatch(friction_scale=0.5, mass_scale=1.5)
    val = run_validation(p, task, model, open_loop=True, closed_loop=False, world=world)
    rep = val.report["sim"]
    assert rep["friction_scale"] == 0.5 and rep["mass_scale"] == 1.5
    ref = pusher_reference(p, task, model.params)
    _, same = replay(mismatched_scene(model, world), ref)
    _, nominal = replay(model, ref)
    assert rep["final_position_error_m"] == pytest.approx(same["final_position_error_m"])
    assert abs(rep["final_position_error_m"] - nominal["final_position_error_m"]) > 1e-3
