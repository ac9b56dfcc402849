"""The acrobot task through its contract: MJCF numbers, equations against MuJoCo, MuJoCo run."""

import casadi as ca
import mujoco
import numpy as np
import pytest

from tasks import acrobot
from toolkit.task import check_task

SC = acrobot.SCENARIOS["swing_up"]


@pytest.fixture(scope="module")
def model():
    return acrobot.load_model(SC)


def test_the_package_follows_the_task_contract_with_the_benchmark_scenario():
    check_task(acrobot)
    assert set(acrobot.SCENARIOS) == {"swing_up"}


def test_numbers_read_from_the_mjcf_are_the_reference_values(model):
    # REFERENCE.md: m = 0.5 kg, l = 0.5 m, lc = 0.2 m, I = 0.5 kg m^2; |u| <= 10 N m
    got = (model.m, model.l, model.lc, model.I, model.u_max, model.g)
    assert got == (0.5, 0.5, 0.2, 0.5, 10.0, 9.81)
    data = mujoco.MjData(model.mj)
    mujoco.mj_step(model.mj, data, nstep=100)  # hanging at rest stays at rest
    assert np.abs(data.qpos).max() < 1e-12


def test_mass_matrix_and_forces_match_mujoco_on_random_states(model):
    q, v, u = ca.SX.sym("q", 2), ca.SX.sym("v", 2), ca.SX.sym("u")
    M, rhs = acrobot.dynamics(q, v, u, model)
    f = ca.Function("f", [q, v, u], [M, rhs])
    data = mujoco.MjData(model.mj)
    full = np.zeros((2, 2))
    rng = np.random.default_rng(1)
    for _ in range(10):
        data.qpos[:], data.qvel[:] = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2)
        mujoco.mj_forward(model.mj, data)
        mujoco.mj_fullM(model.mj, data, full)
        Mc, rc = (np.array(a) for a in f(data.qpos, data.qvel, 1.5))
        np.testing.assert_allclose(Mc, full, atol=1e-12)
        np.testing.assert_allclose(rc.ravel(), [0.0, 1.5] - data.qfrc_bias, atol=1e-10)


@pytest.fixture(scope="module")
def plan(model):
    return acrobot.plan(SC, model)


def test_the_swing_up_solves_to_upright_at_rest(plan):
    assert plan.status == "solved", plan.summary()
    assert plan.stats["max_dynamics_defect"] <= 1e-6
    np.testing.assert_allclose(plan.x("q")[-1], [np.pi, 0.0], atol=1e-6)
    np.testing.assert_allclose(plan.x("v")[-1], [0.0, 0.0], atol=1e-6)


def test_mujoco_tracking_the_plan_ends_near_upright(plan, model):
    # Measured: the first-order plan (dt 0.05 s) and MuJoCo part by up to 0.55 rad mid-swing;
    # TVLQR brings MuJoCo to (pi + 0.12, -0.03) rad, 0.23 rad/s at the end of the plan.
    rep = acrobot.validate(plan, SC, model)
    q = np.array(rep["final_state"][:2])
    assert np.abs(q - [np.pi, 0.0]).max() < 0.15
    assert rep["final_state_error"] < 0.3
    assert rep["max_angle_error"] < 0.6
    assert rep["max_torque"] <= 10.0
