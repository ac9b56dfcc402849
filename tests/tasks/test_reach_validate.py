"""Reach validation: torque replay in MuJoCo (feed-forward + PD) and the report of the checks."""

import json

import numpy as np
import pytest

from tasks.reach import SCENARIOS, load_model, plan, validate
from tasks.reach.validate import audit, replay

SCENARIO = SCENARIOS["two_boxes"]
FINAL_TOL = 0.01  # end effector vs B in MuJoCo at the plan's end [m] (implicit Euler, h = 50 ms)


@pytest.fixture(scope="module")
def model():
    return load_model(SCENARIO)


@pytest.fixture(scope="module")
def sd_plan(model):
    return plan(SCENARIO, model)


def test_planned_torques_with_a_small_pd_reach_the_goal_in_mujoco_without_contact(model, sd_plan):
    ro, sim = replay(sd_plan, SCENARIO, model, settle=0.5)
    assert sim["final_position_error_m"] <= FINAL_TOL
    assert sim["settled_position_error_m"] < 1e-4  # the PD holds the last node
    assert sim["max_penetration_m"] == 0.0 and sim["contact_steps"] == 0
    assert sim["clipped_steps"] == 0
    # MuJoCo's closest approach is near the planned (Coal) one, not far above or below it
    assert abs(ro.min_distance - audit(sd_plan, model).min_distance) < 5e-3
    # the planned torques do most of the work; the PD corrects the discretisation error
    k = int(round(sd_plan.t()[-1] / model.mj_model.opt.timestep))
    rms = lambda x: np.sqrt(np.mean(x[:k] ** 2, axis=0))  # noqa: E731
    assert np.all(rms(ro.tau - ro.tau_ff) < 0.6 * rms(ro.tau_ff))
    assert sim["max_feedback_torque_nm"] < 0.1 * model.tau_max.max()


def test_open_loop_torques_alone_drift_so_the_pd_term_is_needed(model, sd_plan):
    _, sim = replay(sd_plan, SCENARIO, model, kp=0.0, kd=0.0)
    assert sim["final_position_error_m"] > 5 * FINAL_TOL


def test_validate_reports_the_audit_and_the_replay_as_json(model, sd_plan):
    report = validate(sd_plan, SCENARIO, model)
    back = json.loads(json.dumps(report))
    assert back["audit"]["ok"] and back["min_clearance_m"] == report["audit"]["min_distance"]
    for key in ("final_position_error_m", "rms_position_error_m", "max_penetration_m"):
        assert key in back["sim"]
