"""Pushing replay and validation: open loop against the plan, plan files, report blocks, HTML."""

import numpy as np
import pytest

from tasks.pushing.geometry import face
from tasks.pushing.model import load_model
from tasks.pushing.outputs import write_playback
from tasks.pushing.reference import pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.scenarios import scenario
from tasks.pushing.solve import plan
from tasks.pushing.validate import run_validation, validate
from toolkit.plan import Plan


@pytest.fixture(scope="module")
def straight():
    task = scenario("straight")
    model = load_model(task)
    p = plan(task, model)
    assert p.success, p.status
    return task, model, p


def test_the_reference_puts_the_pusher_one_radius_off_the_planned_contact(straight):
    task, model, p = straight
    par = model.params
    ref = pusher_reference(p, task, par)
    fc = face("left", par)
    for k in (0, 20, len(ref.t) - 1):
        th = ref.slider_pose[k, 2]
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        contact = ref.slider_pose[k, :2] + R @ (fc.center + p.x("x")[k, 3] * fc.t)
        gap = np.linalg.norm(ref.pusher_xy[k] - contact)
        assert gap == pytest.approx(par.pusher_radius, abs=1e-12)
    assert ref.duration == pytest.approx(p.duration)


def test_straight_push_replays_in_mujoco_to_five_millimetres(straight):
    task, model, p = straight
    assert p.stats["max_complementarity_residual"] <= 1e-6
    _, rep = replay(model, pusher_reference(p, task, model.params))
    assert rep["final_position_error_m"] <= 0.005
    assert rep["final_heading_error_rad"] <= np.radians(1)
    assert rep["contact_agreement"] > 0.95


def test_plan_save_load_replay_gives_the_same_rollout(tmp_path):
    task = scenario("straight", goal=(0.1, 0.0, 0.0), N=20, duration=2.0)
    model = load_model(task)
    p = plan(task, model)
    p.save(tmp_path / "plan.npz")
    back = Plan.load(tmp_path / "plan.npz")
    ro1, _ = replay(model, pusher_reference(p, task, model.params))
    ro2, _ = replay(model, pusher_reference(back, task, model.params))
    assert np.array_equal(ro1.slider_pose, ro2.slider_pose)


def test_validation_report_has_the_open_and_closed_loop_blocks_the_runner_writes():
    task = scenario("straight", goal=(0.1, 0.0, 0.0), N=20, duration=2.0)
    model = load_model(task)
    p = plan(task, model)
    rep = validate(p, task, model, open_loop=True, closed_loop=False)
    assert set(rep) == {"min_clearance_m", "sim", "closed_loop", "audit"}
    assert rep["min_clearance_m"] is None and rep["closed_loop"] is None
    assert rep["audit"]["passed"] and rep["audit"]["status"] == "solved"
    for key in ("final_position_error_m", "final_heading_error_rad", "rms_position_error_m",
                "max_penetration_m", "contact_agreement"):  # fmt: skip
        assert np.isfinite(rep["sim"][key])
    assert rep["sim"]["final_position_error_m"] < 0.005


def test_a_plan_near_obstacles_keeps_clearance_and_mujoco_sees_no_penetration():
    from tasks.pushing.geometry import squares

    task = scenario("straight", obstacles=squares([(0.15, 0.1, 0.03), (0.15, -0.1, 0.03)]))
    model = load_model(task)
    p = plan(task, model)
    val = run_validation(p, task, model, closed_loop=False)
    # the planned slider passes 0.1 - 0.03 - 0.045 = 2.5 cm from each obstacle
    assert val.report["min_clearance_m"] == pytest.approx(0.025, abs=1e-3)
    assert val.report["sim"]["max_penetration_m"] == 0.0
    assert val.open_loop.obstacle_distance.min() == pytest.approx(0.025, abs=2e-3)


def test_playback_html_contains_the_animated_slider_pusher_and_plan_ghost(tmp_path):
    from toolkit.viz.session import read_html_commands

    task = scenario("straight", goal=(0.05, 0.0, 0.0), N=10, duration=1.0)
    model = load_model(task)
    p = plan(task, model)
    ref = pusher_reference(p, task, model.params)
    rollout, _ = replay(model, ref)
    html = write_playback(tmp_path / "playback.html", model, ref, rollout)
    paths = " ".join(str(c.get("path", "")) for c in read_html_commands(html))
    kinds = {c.get("type") for c in read_html_commands(html)}
    assert "bodies/slider" in paths and "bodies/pusher" in paths
    assert "ghosts/plan" in paths
    assert "set_animation" in kinds


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="open-loop pushing is unstable: see issue 4 report")
def test_corridor_push_replays_open_loop_within_3_cm_and_10_degrees():
    task = scenario("corridor")
    model = load_model(task)
    p = plan(task, model)
    _, rep = replay(model, pusher_reference(p, task, model.params))
    assert rep["final_position_error_m"] <= 0.03
    assert rep["final_heading_error_rad"] <= np.radians(10)
    assert rep["max_penetration_m"] == 0.0
