"""Pinocchio vs MuJoCo: joint correspondence, configuration conversion, named disagreements."""

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from toolkit.robot.model import Robot
from toolkit.robot.mujoco_check import (
    compare_with_mujoco,
    match,
    mujoco_inertias,
    mujoco_to_pinocchio_q,
)

ARM3 = Path(__file__).resolve().parents[2] / "models" / "arm3" / "scene.xml"

MIXED_JOINTS = """
<mujoco><compiler angle="radian"/><option gravity="0 -2 -9"/><worldbody>
  <body name="base" pos="0.1 0.2 0.3" quat="0.9 0.1 0.3 0.2"><freejoint name="root"/>
    <geom type="box" size="0.1 0.2 0.05" mass="2"/>
    <body name="multi" pos="0.2 0 0">
      <joint name="m_hinge" type="hinge" axis="0 0.6 0.8" pos="0.05 0 0" range="-1 1"/>
      <joint name="m_slide" type="slide" axis="1 1 0" range="-0.1 0.2" damping="0.4"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="0.7"/>
      <body name="ball" pos="0.3 0 0"><joint name="b" type="ball" armature="0.01"/>
        <geom type="ellipsoid" size="0.05 0.08 0.1" pos="0 0 0.1" mass="0.4"/>
        <site name="tip" pos="0 0 0.2"/></body>
    </body>
  </body>
  <body name="side" pos="0 1 0"><joint name="side_j" axis="1 0 0" ref="0.3"/>
    <geom type="sphere" size="0.1" pos="0 0 -0.2" mass="1.5"/></body>
</worldbody></mujoco>"""


def test_free_ball_and_multi_joint_bodies_agree_with_mujoco_placements():
    robot = Robot.from_mjcf(MIXED_JOINTS)
    kinds = [robot.model.joints[j].shortname() for j in range(1, robot.model.njoints)]
    assert kinds[:3] == ["JointModelFreeFlyer", "JointModelComposite", "JointModelSpherical"]
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    assert robot.nv == m.nv
    corr = match(robot.model, m)
    rng = np.random.default_rng(2)
    for _ in range(5):
        d.qpos[:] = m.qpos0 + 0.3 * rng.normal(size=m.nq)
        mujoco.mj_normalizeQuat(m, d.qpos)
        mujoco.mj_kinematics(m, d)
        q = mujoco_to_pinocchio_q(robot.model, m, corr, d.qpos)
        tip = robot.frame_position("tip", q)
        assert np.abs(tip - d.site_xpos[m.site("tip").id]).max() < 1e-9
    assert np.allclose(robot.model.gravity.linear, [0, -2, -9])


def test_compare_with_mujoco_names_wrong_damping_limits_and_axes():
    robot = Robot.from_mjcf(ARM3)
    model = robot.model.copy()
    model.damping[1] = 3.0
    model.upperPositionLimit[2] = 0.5
    problems = compare_with_mujoco(model, robot.mj_model)
    assert any("'j2': damping" in p for p in problems)
    assert any("'j3': limits" in p for p in problems)
    model = robot.model.copy()
    model.jointPlacements[2] = pin.SE3(pin.rpy.rpyToMatrix(0.3, 0, 0), np.array([0.4, 0, 0]))
    problems = compare_with_mujoco(model, robot.mj_model)
    assert any("'link2' is placed differently" in p for p in problems)


def test_inertias_read_from_mujoco_put_the_centre_of_mass_where_mujoco_does():
    robot = Robot.from_mjcf(MIXED_JOINTS)
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    corr = match(robot.model, m)
    model = robot.model.copy()
    for jid, inertia in mujoco_inertias(robot.model, m, corr).items():
        model.inertias[jid] = inertia
    data = model.createData()
    rng = np.random.default_rng(4)
    for _ in range(3):  # configurations other than the one the inertias were read at
        d.qpos[:] = m.qpos0 + 0.5 * rng.normal(size=m.nq)
        mujoco.mj_normalizeQuat(m, d.qpos)
        mujoco.mj_forward(m, d)
        q = mujoco_to_pinocchio_q(model, m, corr, d.qpos)
        com = pin.centerOfMass(model, data, q)
        np.testing.assert_allclose(com, d.subtree_com[0], atol=1e-12)
    assert compare_with_mujoco(robot.model, m) == []
