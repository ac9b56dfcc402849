"""The Menagerie Panda and FR3 (models/menagerie): loaded without ignore, checked against MuJoCo."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from toolkit.dry_friction import add_robot_dry_friction
from toolkit.problem import Problem
from toolkit.robot.model import Robot
from toolkit.robot.mujoco_elements import element_errors

MENAGERIE = Path(__file__).resolve().parents[2] / "models" / "menagerie"
TOL = 1e-10


@pytest.fixture(scope="module")
def panda() -> Robot:
    return Robot.from_mjcf(MENAGERIE / "panda.xml")


def home(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    key = robot.mj_model.key("home")
    return key.qpos.copy(), key.ctrl.copy()


def test_the_menagerie_panda_loads_without_ignore_with_its_coupling_and_actuators(panda):
    assert panda.ignored == [] and (panda.nq, panda.nv, panda.nu) == (9, 9, 8)
    (split,) = panda.tendons
    assert split.name == "split" and split.coef == (0.5, 0.5)
    (fingers,) = panda.equalities
    assert fingers.kind == "joint" and fingers.objects == ("finger_joint1", "finger_joint2")
    kinds = [a.kind for a in panda.actuators]
    assert kinds == ["position"] * 7 + ["general"]
    assert panda.actuators[0].kp == 4500 and panda.actuators[0].kv == 450
    assert panda.actuators[7].transmission == "tendon" and panda.actuators[7].target == "split"
    assert panda.actuator_force_limits()[4].tolist() == [-12.0, 12.0]
    assert np.allclose(panda.model.armature[:7], 0.1) and np.allclose(panda.model.damping, 1.0)


def test_the_menagerie_panda_matches_mujoco_at_random_states(panda):
    m, rng = panda.mj_model, np.random.default_rng(0)
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    for _ in range(4):
        qpos, qvel = rng.uniform(lo, hi), rng.uniform(-1, 1, 9)
        ctrl = rng.uniform(m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
        errors = element_errors(panda, qpos, qvel, ctrl)
        assert max(errors.values()) < TOL, errors


def test_the_finger_coupling_is_the_residual_q1_minus_q2_with_its_jacobian(panda):
    q, _ = home(panda)
    q[7:] = [0.03, 0.01]
    assert panda.equality_residual(q).tolist() == pytest.approx([0.02])
    J = panda.equality_jacobian(q)
    assert J.shape == (1, 9) and J[0, 7:].tolist() == [1.0, -1.0] and not J[0, :7].any()


def test_the_home_keyframe_is_held_by_the_panda_servos_against_gravity_in_mujoco(panda):
    m, d = panda.mj_model, mujoco.MjData(panda.mj_model)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    qpos0, ctrl = home(panda)
    for _ in range(500):  # 1 s at 2 ms
        mujoco.mj_step(m, d)
    assert np.abs(d.qpos[:7] - qpos0[:7]).max() < 0.02  # servo offset under gravity
    tau = panda.actuator_force(d.qpos, np.zeros(9), ctrl)
    g = panda.rnea(d.qpos, np.zeros(9), np.zeros(9))
    assert np.abs(tau[:7] - g[:7]).max() < 0.5  # the servos hold gravity at rest [N m]


def test_the_menagerie_fr3_loads_with_frictionloss_and_matches_mujoco():
    fr3 = Robot.from_mjcf(MENAGERIE / "fr3.xml")
    assert fr3.ignored == [] and fr3.nv == 7
    assert fr3.frictionloss.tolist() == [1.137] * 4 + [0.763, 0.44, 0.248]
    assert fr3.elements.actuator_clamp[0][1:] == (-87.0, 87.0)
    m, rng = fr3.mj_model, np.random.default_rng(1)
    for _ in range(3):
        qpos = rng.uniform(m.jnt_range[:, 0], m.jnt_range[:, 1])
        ctrl = rng.uniform(m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
        errors = element_errors(fr3, qpos, rng.uniform(-1, 1, 7), ctrl)
        assert max(errors.values()) < TOL, errors
    prob = Problem("p")
    v = prob.state("v", 7)
    friction = add_robot_dry_friction(prob.phase("ph", N=2, duration=1.0), fr3, v)
    assert friction.names == tuple(f"fr3_joint{i}" for i in range(1, 8))


def test_a_torque_plan_drives_the_panda_servos_through_ctrl_for_torque(panda):
    m, d = panda.mj_model, mujoco.MjData(panda.mj_model)
    rng = np.random.default_rng(4)
    for _ in range(3):
        qpos, _ = home(panda)
        qpos[:7] += rng.uniform(-0.3, 0.3, 7)
        qvel = np.r_[rng.uniform(-0.5, 0.5, 7), 0.0, 0.0]
        tau = np.r_[panda.rnea(qpos, qvel, rng.uniform(-1, 1, 9))[:7], 0.0, 0.0]
        tau[:4], tau[4:7] = np.clip(tau[:4], -80, 80), np.clip(tau[4:7], -11, 11)
        ctrl = panda.ctrl_for_torque(qpos, qvel, tau)
        d.qpos[:], d.qvel[:], d.ctrl[:] = qpos, qvel, ctrl
        mujoco.mj_forward(m, d)
        assert np.abs(d.qfrc_actuator[:7] - tau[:7]).max() < 1e-9  # the servos give the torque
        assert np.abs(panda.actuator_force(qpos, qvel, ctrl) - d.qfrc_actuator).max() < 1e-9
