"""Loading robots from MJCF/URDF: MuJoCo consistency check, repair, errors that name the problem."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from toolkit.errors import FrameError, ModelError, ShapeError
from toolkit.robot.model import Robot
from toolkit.robot.mujoco_check import compare_with_mujoco

ROOT = Path(__file__).resolve().parents[2]
ARM3 = ROOT / "models" / "arm3" / "scene.xml"

TWO_TOP_LEVEL_BODIES = """
<mujoco><compiler angle="radian"/><worldbody>
  <body name="arm" pos="0 0 0.5"><joint name="a1" axis="0 1 0"/>
    <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body>
  <body name="second" pos="1 0 0.2"><joint name="s1" type="slide" axis="1 0 0"/>
    <geom type="box" size="0.1 0.1 0.1" density="500"/></body>
</worldbody></mujoco>"""

BODY_IN_FRAME = """
<mujoco><compiler angle="degree"/><worldbody>
  <body name="arm" pos="0 0 0.5"><joint name="a1" axis="0 1 0"/>
    <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/>
    <frame pos="0.3 0 0" euler="0 0 30">
      <body name="framed"><joint name="f1" axis="1 0 0"/>
        <geom type="sphere" size="0.05" pos="0.1 0 0" density="800"/></body>
    </frame>
  </body>
</worldbody></mujoco>"""

GEOM_MASSES = """
<mujoco><compiler angle="radian"/>
  <default><default class="heavy"><geom mass="3"/></default></default>
  <worldbody>
  <body name="l1"><joint name="j1" axis="0 0 1"/>
    <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.03" class="heavy"/>
    <body name="l2" pos="0.4 0 0"><joint name="j2" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
      <geom type="sphere" pos="0.3 0 0" size="0.05" mass="0.25"/></body>
  </body>
</worldbody></mujoco>"""


def test_arm3_scene_loads_with_three_joints_collision_geometry_and_mujoco_model():
    robot = Robot.from_mjcf(ARM3)
    assert (robot.nq, robot.nv, robot.mj_model.nu) == (3, 3, 3)
    names = {g.name for g in robot.collision_model.geometryObjects}
    assert {"link1", "link2", "link3"} <= names


def test_arm3_dynamics_agree_with_mujoco_including_damping_and_armature():
    robot = Robot.from_mjcf(ARM3)
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    rng = np.random.default_rng(0)
    assert m.dof_damping.min() > 0 and m.dof_armature.min() > 0
    for _ in range(5):
        q, v, a = rng.uniform(-2, 2, (3, 3))
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        d.qacc[:] = a
        mujoco.mj_inverse(m, d)
        assert d.ncon == 0
        assert np.abs(robot.rnea(q, v, a) - d.qfrc_inverse).max() < 1e-9
        M = np.zeros((3, 3))
        mujoco.mj_fullM(m, d, M)
        assert np.abs(robot.mass_matrix(q) - M).max() < 1e-12
        d.ctrl[:] = rng.uniform(-5, 5, 3)
        mujoco.mj_forward(m, d)
        assert np.abs(robot.forward_dynamics(q, v, d.ctrl) - d.qacc).max() < 1e-9
        site = m.site("ee").id
        assert np.abs(robot.frame_position("ee", q) - d.site_xpos[site]).max() < 1e-12


def pinocchio_parser_model(xml: str, tmp_path: Path) -> pin.Model:
    path = tmp_path / "model.xml"
    path.write_text(xml)
    return pin.buildModelFromMJCF(str(path))


def test_check_catches_pinocchios_dropped_second_top_level_body_and_mujoco_keeps_it(tmp_path):
    robot = Robot.from_mjcf(TWO_TOP_LEVEL_BODIES)
    problems = compare_with_mujoco(pinocchio_parser_model(TWO_TOP_LEVEL_BODIES, tmp_path),
                                   robot.mj_model)  # fmt: skip
    assert any("'second' is missing" in p for p in problems)
    assert robot.nv == 2 == robot.mj_model.nv
    assert [robot.model.names[j] for j in range(1, robot.model.njoints)] == [
        robot.mj_model.joint(j).name for j in range(robot.mj_model.njnt)
    ]


def test_check_catches_pinocchios_body_dropped_in_a_frame_and_mujoco_places_it(tmp_path):
    robot = Robot.from_mjcf(BODY_IN_FRAME)
    problems = compare_with_mujoco(pinocchio_parser_model(BODY_IN_FRAME, tmp_path), robot.mj_model)
    assert any("'framed' is missing" in p for p in problems)
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    d.qpos[:] = [0.4, -0.7]
    mujoco.mj_kinematics(m, d)
    R = robot.frame_rotation("framed", d.qpos)
    assert np.abs(R - d.xmat[m.body("framed").id].reshape(3, 3)).max() < 1e-12


def test_geom_masses_given_in_classes_and_on_geoms_come_out_as_in_mujoco(tmp_path):
    problems = compare_with_mujoco(
        pinocchio_parser_model(GEOM_MASSES, tmp_path), Robot.from_mjcf(GEOM_MASSES).mj_model
    )
    assert any("mass" in p for p in problems)
    robot = Robot.from_mjcf(GEOM_MASSES)
    masses = [robot.model.inertias[j].mass for j in (1, 2)]
    assert np.allclose(masses, [3.0, 1.25], atol=1e-12)


def test_mjcf_string_resolves_relative_mesh_paths_against_base_dir(tmp_path):
    (tmp_path / "assets").mkdir()
    verts = [(x, y, z) for x in (0, 0.1) for y in (0, 0.1) for z in (0, 0.1)]
    faces = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
    obj = "".join(f"v {x} {y} {z}\n" for x, y, z in verts)
    obj += "".join("f " + " ".join(map(str, f)) + "\n" for f in faces)
    (tmp_path / "assets" / "cube.obj").write_text(obj)
    xml = """<mujoco><compiler meshdir="assets"/><asset><mesh name="cube" file="cube.obj"/></asset>
      <worldbody><body name="b"><joint name="j" axis="0 0 1"/>
      <geom type="mesh" mesh="cube" mass="0.5"/></body></worldbody></mujoco>"""
    robot = Robot.from_mjcf(xml, base_dir=tmp_path)
    assert robot.model.inertias[1].mass == pytest.approx(0.5)
    assert len(robot.collision_model.geometryObjects) == 1


def test_missing_mjcf_file_and_mujoco_errors_raise_model_error(tmp_path):
    with pytest.raises(ModelError, match="not found"):
        Robot.from_mjcf(tmp_path / "nope.xml")
    with pytest.raises(ModelError, match="MuJoCo cannot (read|compile) the MJCF string"):
        Robot.from_mjcf(
            "<mujoco><worldbody><body><joint type='bogus'/></body></worldbody></mujoco>"
        )


def test_urdf_with_a_missing_mesh_raises_model_error_naming_the_mesh(tmp_path):
    urdf = """<robot name="r"><link name="base"/>
      <link name="l1"><inertial><mass value="1"/>
        <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><mesh filename="package://ghost_pkg/meshes/arm.stl"/></geometry>
        </collision></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"""
    path = tmp_path / "r.urdf"
    path.write_text(urdf)
    with pytest.raises(ModelError, match="ghost_pkg/meshes/arm.stl"):
        Robot.from_urdf(path, package_dirs=[tmp_path])
    assert Robot.from_urdf(path, geometry=False).nq == 1


def test_unknown_frame_raises_frame_error_naming_it_and_close_names():
    robot = Robot.from_mjcf(ARM3)
    with pytest.raises(FrameError, match="unknown frame 'link4'.*link1"):
        robot.frame_position("link4", np.zeros(3))


def test_wrong_input_sizes_raise_shape_errors():
    robot = Robot.from_mjcf(ARM3)
    with pytest.raises(ShapeError, match="q has 2 elements, expected 3"):
        robot.mass_matrix(np.zeros(2))
    with pytest.raises(ShapeError, match="v has 4"):
        robot.rnea(np.zeros(3), np.zeros(4), np.zeros(3))


ONE_HINGE = """
<mujoco><worldbody><body name="bob"><joint name="swing" axis="0 1 0" armature="0.02"/>
  <geom type="sphere" pos="0 0 -0.5" size="0.05" mass="1"/></body></worldbody></mujoco>"""


def test_a_one_dof_robot_returns_a_1_by_1_mass_matrix_and_a_6_by_1_jacobian():
    robot = Robot.from_mjcf(ONE_HINGE)
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    d.qpos[:] = 0.3
    mujoco.mj_forward(m, d)
    M_ref = np.zeros((1, 1))
    mujoco.mj_fullM(m, d, M_ref)
    M = robot.mass_matrix([0.3])
    assert M.shape == (1, 1) and abs(M[0, 0] - M_ref[0, 0]) < 1e-12
    assert robot.frame_jacobian("bob", [0.3]).shape == (6, 1)
    assert robot.frame_position("bob", [0.3]).shape == (3,)
    assert robot.rnea([0.3], [0.0], [0.0]).shape == (1,)
