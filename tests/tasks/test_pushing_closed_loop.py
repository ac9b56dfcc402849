"""Closed-loop pushing in MuJoCo: re-planning beats open loop, falls back, is deterministic."""

import numpy as np
import pytest

from tasks.pushing.closed_loop import ClosedLoopOptions, contact_coordinate, run_closed_loop
from tasks.pushing.problem import face, pusher_reference, scenario
from tasks.pushing.replay import replay
from tasks.pushing.solve import plan_push


def nominal(name, **overrides):
    task = scenario(name, **overrides)
    scene = task.scene()
    plan = plan_push(task, scene.params)
    assert plan.success, plan.summary()
    return task, scene, plan


@pytest.fixture(scope="module")
def corridor():
    return nominal("corridor")


def test_closed_loop_beats_open_loop_on_the_rotating_corridor_push(corridor):
    task, scene, plan = corridor
    _, open_loop = replay(scene, pusher_reference(plan, task, scene.params))
    _, closed, ctrl = run_closed_loop(task, scene, plan)
    assert (
        open_loop["final_position_error_m"] > 0.05
        or np.degrees(open_loop["final_heading_error_rad"]) > 10
    )
    assert closed["final_position_error_m"] <= 0.01
    assert np.degrees(closed["final_heading_error_rad"]) <= 3.0
    assert closed["max_penetration_m"] == 0.0
    assert closed["replans"] >= 80 and closed["control_rate_hz"] == 10.0
    assert closed["fallbacks"] <= 0.2 * closed["replans"]
    iters = [r.iterations for r in ctrl.rh.records if r.status == "solved"]
    assert np.median(iters) < 60  # warm starts: a few tens of iterations per re-plan


def test_an_impossible_time_budget_falls_back_and_the_run_goes_on(corridor):
    task, scene, plan = corridor
    opts = ClosedLoopOptions(time_budget_s=1e-6)
    rollout, report, ctrl = run_closed_loop(task, scene, plan, opts)
    assert report["replans"] >= 80
    assert report["fallbacks"] == report["replans"]
    assert all(r.fallback and r.reason for r in ctrl.rh.records)
    assert rollout.t[-1] >= plan.duration  # the rollout ran to the end on the nominal plan
    _, open_loop = replay(scene, pusher_reference(plan, task, scene.params))
    assert report["final_position_error_m"] == pytest.approx(
        open_loop["final_position_error_m"], abs=2e-3
    )


def test_the_closed_loop_is_deterministic_without_a_wall_time_budget():
    task, scene, plan = nominal("slipping", N=40)
    opts = ClosedLoopOptions(time_budget_s=None, replan_period=0.5)
    a, ra, _ = run_closed_loop(task, scene, plan, opts)
    b, rb, _ = run_closed_loop(task, scene, plan, opts)
    np.testing.assert_array_equal(a.slider_pose, b.slider_pose)
    assert ra["final_position_error_m"] == rb["final_position_error_m"]


def test_contact_coordinate_inverts_the_planned_pusher_position(corridor):
    task, scene, plan = corridor
    par = scene.params
    ref = pusher_reference(plan, task, par)
    s_plan = plan.x("x")[:, 3]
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
@pytest.mark.parametrize(
    "mu, mass", [(1.2, 1.0), (0.8, 1.0), (1.0, 1.2), (1.0, 0.8), (1.2, 1.2), (0.8, 0.8)]
)
def test_corridor_survives_plus_minus_20_percent_friction_and_mass(corridor, mu, mass):
    import mujoco

    task, nominal_scene, plan = corridor
    scene = task.scene(mu_ground=nominal_scene.params.mu_ground * mu)
    body = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, "slider")
    scene.model.body_mass[body] *= mass
    scene.model.body_inertia[body] *= mass
    _, rep, _ = run_closed_loop(task, scene, plan, params=nominal_scene.params)
    assert rep["final_position_error_m"] <= 0.02
    assert np.degrees(rep["final_heading_error_rad"]) <= 5.0
    assert rep["max_penetration_m"] == 0.0
