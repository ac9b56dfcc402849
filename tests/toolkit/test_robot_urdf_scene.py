"""URDF robots as MuJoCo scenes: example-robot-data's panda and ur5 agree with Pinocchio, step."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh

from toolkit.errors import ModelError
from toolkit.robot.model import Robot
from toolkit.robot.mujoco_check import compare_with_mujoco
from toolkit.robot.urdf_scene import UrdfScene, urdf_to_mujoco

SHARE = Path(
    importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share")
)
ROBOTS = SHARE / "example-robot-data" / "robots"
FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
ARMS = {
    "panda": (ROBOTS / "panda_description/urdf/panda.urdf", FINGERS,
              [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
    "ur5": (ROBOTS / "ur_description/urdf/ur5_robot.urdf", [],
            [0.0, -1.2, 1.0, -1.4, -1.57, 0.0]),
}  # fmt: skip


@pytest.fixture(scope="module", params=sorted(ARMS))
def arm(request):
    urdf, lock, home = ARMS[request.param]
    scene = urdf_to_mujoco(urdf, [SHARE], lock_joints=lock, armature=0.01)
    robot = Robot.from_urdf(urdf, package_dirs=[SHARE], lock_joints=lock, geometry=False)
    robot.model.armature[:] = 0.01  # the URDF has no rotor inertia: give Pinocchio the same
    return scene, robot, np.array(home)


def test_the_scene_compiles_and_agrees_with_pinocchios_model_of_the_urdf(arm):
    scene, robot, _ = arm
    m = scene.compile()
    assert (m.nq, m.nv, m.nu) == (robot.nq, robot.nv, robot.nv)
    assert compare_with_mujoco(robot.model, m) == []  # bodies, inertias, limits, M, bias
    assert np.allclose(m.actuator_ctrlrange[:, 1], scene.effort)
    assert np.allclose(robot.model.effortLimit, scene.effort)
    assert all(m.geom_contype == 1) and all(m.geom_conaffinity == 0)
    assert (m.geom_type == mujoco.mjtGeom.mjGEOM_MESH).sum() >= robot.nv
    from_scene = scene.robot()
    assert from_scene.nq == robot.nq and len(from_scene.collision_model.geometryObjects) == m.ngeom


def test_the_scene_holds_and_tracks_under_computed_torque_gravity_compensation_for_5_s(arm):
    scene, robot, home = arm
    m = scene.compile()
    d = mujoco.MjData(m)
    d.qpos[:] = home
    for _ in range(int(1.0 / m.opt.timestep)):  # gravity compensation alone holds the pose
        d.ctrl[:] = robot.rnea(d.qpos, d.qvel, np.zeros(m.nv))
        mujoco.mj_step(m, d)
    assert np.abs(d.qpos - home).max() < 1e-6
    d.qpos[:] = home + 0.05  # then a computed-torque PD (Kp 400, Kd 40) pulls a 0.05 rad offset
    d.qvel[:] = 0.0
    worst = 0.0
    for _ in range(int(5.0 / m.opt.timestep)):
        a = 400.0 * (home - d.qpos) - 40.0 * d.qvel
        d.ctrl[:] = robot.rnea(d.qpos, d.qvel, a)
        worst = max(worst, np.abs(d.ctrl / scene.effort).max())
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos)) and worst < 1.0  # never at the effort limit
    assert np.abs(d.qpos - home).max() < 1e-6 and np.abs(d.qvel).max() < 1e-5


def test_a_table_and_a_free_object_attach_through_the_spec_and_the_object_rests(arm):
    scene, _, home = arm
    s = UrdfScene(scene.spec.copy(), scene.urdf, scene.joints, scene.effort)
    s.add_box("table", [0.6, 0.6, 0.04], [0.6, 0.0, 0.2])
    s.add_box("puck", [0.06, 0.06, 0.04], [0.6, 0.0, 0.25], mass=0.2)
    m = s.compile()
    d = mujoco.MjData(m)
    d.qpos[: len(home)] = home
    mujoco.mj_kinematics(m, d)
    for _ in range(500):
        d.qfrc_applied[: len(home)] = d.qfrc_bias[: len(home)]
        mujoco.mj_step(m, d)
    assert d.xpos[m.body("puck").id][2] == pytest.approx(0.22 + 0.02, abs=2e-3)


def test_dae_collision_meshes_are_converted_and_package_paths_resolved(tmp_path):
    pkg = tmp_path / "my_pkg" / "meshes"
    pkg.mkdir(parents=True)
    trimesh.creation.box([0.1, 0.2, 0.3]).export(pkg / "box.dae")
    urdf = tmp_path / "r.urdf"
    urdf.write_text("""<robot name="r"><link name="base"/>
      <link name="l1"><inertial><mass value="1"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><mesh filename="package://my_pkg/meshes/box.dae"/></geometry>
        </collision></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="1"/>
        <dynamics damping="0.2"/></joint></robot>""")
    scene = urdf_to_mujoco(urdf, [tmp_path], mesh_dir=tmp_path / "converted")
    m = scene.compile()
    assert list((tmp_path / "converted").glob("box_*.stl"))
    g = int(np.flatnonzero(m.geom_type == mujoco.mjtGeom.mjGEOM_MESH)[0])
    verts = m.mesh_vert[m.mesh_vertadr[m.geom_dataid[g]] :][: m.mesh_vertnum[m.geom_dataid[g]]]
    assert np.allclose(np.sort(np.ptp(verts, axis=0)), [0.1, 0.2, 0.3], atol=1e-6)
    assert m.dof_damping[0] == pytest.approx(0.2) and m.jnt_range[0] == pytest.approx([-1, 1])
    assert m.actuator_ctrlrange[0] == pytest.approx([-5, 5])


def test_mimic_joints_unknown_locks_and_missing_meshes_are_refused_by_name(tmp_path):
    urdf = ARMS["panda"][0]
    with pytest.raises(ModelError, match="mimic joints \\['panda_finger_joint2'\\]"):
        urdf_to_mujoco(urdf, [SHARE])
    with pytest.raises(ModelError, match="unknown joints \\['thumb'\\]"):
        urdf_to_mujoco(urdf, [SHARE], lock_joints=["thumb"])
    with pytest.raises(ModelError, match="mesh 'package://example-robot-data.*not found"):
        urdf_to_mujoco(urdf, [tmp_path], lock_joints=FINGERS)


def test_a_tool_and_tip_site_attached_to_the_panda_hand_follow_the_robot_model():
    """How a pushing task equips the arm: a vertical rod and a tip site on the hand body."""
    urdf, lock, home = ARMS["panda"]
    scene = urdf_to_mujoco(urdf, [SHARE], lock_joints=lock)
    hand = scene.spec.body("panda_hand")
    hand.add_geom(name="rod", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.01, 0.1, 0],
                  pos=[0, 0, 0.2], mass=0.1, contype=1, conaffinity=0)  # fmt: skip
    hand.add_site(name="tip", pos=[0, 0, 0.31])
    robot = scene.robot()
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    q = np.array(home) + 0.2
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    assert np.abs(robot.frame_position("tip", q) - d.site_xpos[m.site("tip").id]).max() < 1e-12
    assert robot.model.inertias[7].mass > 0.1  # the rod's mass rides on joint 7
