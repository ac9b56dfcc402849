"""The arm-pushing task on the MuJoCo Menagerie's Panda (load_model(..., robot="menagerie"))."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest

import tasks.arm_pushing as ap
from tasks.arm_pushing.control import closed_loop_defaults
from tasks.arm_pushing.model import MENAGERIE_PANDA, ROBOTS, TIP_SITE, build_model
from tasks.arm_pushing.sim import ActuatorInverse
from tasks.arm_pushing.validate import audit, run_closed_loop, run_open_loop
from toolkit.errors import ModelError
from toolkit.robot.model import Robot

UNTIMED = closed_loop_defaults().changed(time_budget_s=None)


@pytest.fixture(scope="module")
def menagerie_world():
    return build_model(robot="menagerie")


def test_the_menagerie_world_keeps_the_menageries_arm_numbers_with_the_fingers_locked(
    menagerie_world,
):
    m, shipped = menagerie_world, Robot.from_mjcf(MENAGERIE_PANDA, geometry=False)
    assert m.joints == [f"panda_joint{i}" for i in range(1, 8)] and m.robot.nq == 7
    assert np.allclose(m.robot.model.armature, 0.1) and np.allclose(m.robot.model.damping, 1.0)
    assert m.effort.tolist() == [87.0] * 4 + [12.0] * 3  # the servos' forcerange
    assert np.allclose(m.q_lo, shipped.mj_model.jnt_range[:7, 0])
    assert np.allclose(m.q_hi, shipped.mj_model.jnt_range[:7, 1])
    link_mass = [shipped.model.inertias[j].mass for j in range(1, 8)]
    world = m.model
    for i, name in enumerate(["link1", "link2", "link3", "link4", "link5", "link6"], start=1):
        body = mujoco.mj_name2id(world, mujoco.mjtObj.mjOBJ_BODY, f"panda_{name}")
        assert world.body_mass[body] == pytest.approx(link_mass[i - 1])
    q = np.array([0.1, -0.3, 0.2, -2.0, 0.1, 1.8, 0.5])
    q_full = np.r_[q, 0.0, 0.0]  # the fingers closed, as locked
    hand = shipped.frame_placement("hand", q_full)
    assert np.abs(m.robot.frame_placement("panda_hand", q) - hand).max() < 1e-12


def test_an_unknown_robot_is_refused_naming_the_choices():
    with pytest.raises(ModelError, match="unknown robot 'ur5'.*example-robot-data, menagerie"):
        build_model(robot="ur5")
    assert ROBOTS == ("example-robot-data", "menagerie")


def test_a_short_push_on_the_menagerie_panda_runs_in_mujoco_open_and_closed_loop():
    sc = replace(ap.SCENARIOS["free"], name="short", goal=(0.12, 0.04, 0.0), duration=3.0, N=15)
    m = ap.load_model(sc, robot="menagerie")
    plan = ap.plan(sc, m)
    assert plan.success, plan.status
    q = plan.x("q")
    tips = np.array([m.robot.frame_position(TIP_SITE, qk) for qk in q[1:]])
    assert np.abs(tips[:, 2] - m.tip_height).max() < 1e-6
    assert audit(plan, sc, m)["passed"]
    _, ol = run_open_loop(plan, sc, m)
    assert ol["arm_collisions"] == 0 and ol["max_torque_ratio"] < 1.0
    _, cl, _ = run_closed_loop(plan, sc, m, UNTIMED)
    assert cl["final_position_error_m"] < 0.01 and cl["final_heading_error_rad"] < np.radians(3)
    assert cl["arm_collisions"] == 0 and cl["max_joint_limit_violation_rad"] == 0.0


@pytest.mark.slow
def test_the_corridor_on_the_menagerie_panda_meets_the_arm_pushing_targets():
    sc = ap.SCENARIOS["corridor"]
    m = ap.load_model(sc, robot="menagerie")
    plan = ap.plan(sc, m)
    assert plan.success and audit(plan, sc, m)["passed"]
    _, cl, _ = run_closed_loop(plan, sc, m, UNTIMED)
    assert cl["final_position_error_m"] < 0.01 and cl["final_heading_error_rad"] < np.radians(3)
    assert cl["arm_collisions"] == 0 and cl["max_joint_limit_violation_rad"] == 0.0
    assert cl["max_torque_ratio"] <= 1.0 and cl["max_penetration_m"] < 1e-3


def test_the_menagerie_world_drives_its_own_position_servos_to_the_wanted_torques(
    menagerie_world,
):
    m = menagerie_world
    world = m.model
    aid = [mujoco.mj_name2id(world, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{n}_motor") for n in m.joints]
    servo = int(mujoco.mjtBias.mjBIAS_AFFINE)  # position servos: bias -kp q - kv v
    assert all(world.actuator_biastype[i] == servo for i in aid)
    d = mujoco.MjData(world)
    ctrl_for = ActuatorInverse(world, np.array(aid))
    rng = np.random.default_rng(0)
    jid = [mujoco.mj_name2id(world, mujoco.mjtObj.mjOBJ_JOINT, n) for n in m.joints]
    qa, va = world.jnt_qposadr[jid], world.jnt_dofadr[jid]
    for _ in range(5):
        d.qpos[qa] = rng.uniform(m.q_lo + 0.3, m.q_hi - 0.3)
        d.qvel[va] = rng.uniform(-0.5, 0.5, 7)
        tau = rng.uniform(-0.5, 0.5, 7) * m.effort
        mujoco.mj_forward(world, d)
        d.ctrl[aid] = ctrl_for(d, tau)
        mujoco.mj_forward(world, d)
        assert np.abs(d.actuator_force[aid] - tau).max() < 1e-9 * m.effort.max()
