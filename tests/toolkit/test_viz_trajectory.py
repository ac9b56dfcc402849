"""Body trajectories and markers: poses from MuJoCo and from planar poses, checked inputs."""

import mujoco
import numpy as np
import pytest

from toolkit.errors import DataError
from toolkit.viz.trajectory import BodyTrajectory, Marker


def test_poses_from_configurations_are_mujocos_body_poses(scene):
    m = scene.model
    rng = np.random.default_rng(0)
    qpos = np.tile(m.qpos0, (4, 1))
    qpos[:, :3] += rng.normal(scale=0.1, size=(4, 3))
    traj = BodyTrajectory.from_qpos(scene, np.arange(4.0), qpos)
    d = mujoco.MjData(m)
    d.qpos[:] = qpos[2]
    mujoco.mj_kinematics(m, d)
    cube = m.body("cube").id
    np.testing.assert_allclose(traj.positions["cube"][2], d.xpos[cube], atol=1e-15)
    np.testing.assert_allclose(traj.quaternions["cube"][2], d.xquat[cube], atol=1e-15)
    assert set(traj.positions) == set(scene.body_names[1:])


def test_a_planar_pose_becomes_a_yaw_quaternion_at_the_given_height():
    xyt = np.array([[0.1, 0.2, 0.0], [0.3, -0.1, 2.5]])
    traj = BodyTrajectory.from_planar([0.0, 1.0], {"cube": xyt}, {"cube": 0.05})
    np.testing.assert_allclose(traj.positions["cube"], [[0.1, 0.2, 0.05], [0.3, -0.1, 0.05]])
    expected = np.zeros(4)
    mujoco.mju_axisAngle2Quat(expected, np.array([0.0, 0.0, 1.0]), 2.5)
    np.testing.assert_allclose(traj.quaternions["cube"][1], expected, atol=1e-15)
    with pytest.raises(DataError, match="no height"):
        BodyTrajectory.from_planar([0.0, 1.0], {"cube": xyt}, {})


def test_quaternions_are_normalised_and_bad_arrays_are_refused():
    t = np.linspace(0, 1, 5)
    traj = BodyTrajectory(t, {"b": np.zeros((5, 3))}, {"b": np.tile([2.0, 0, 0, 0], (5, 1))})
    np.testing.assert_allclose(traj.quaternions["b"][:, 0], 1.0)
    with pytest.raises(DataError, match=r"\(5, 3\)"):
        BodyTrajectory(t, {"b": np.zeros((4, 3))})
    with pytest.raises(DataError, match="non-decreasing"):
        BodyTrajectory(t[::-1], {"b": np.zeros((5, 3))})
    with pytest.raises(DataError, match="zero quaternion"):
        BodyTrajectory(t, {}, {"b": np.zeros((5, 4))})
    with pytest.raises(DataError, match="not finite"):
        BodyTrajectory(t, {"b": np.full((5, 3), np.nan)})


def test_markers_check_their_kind_shape_and_radius():
    static = Marker("m", np.zeros((3, 3)))
    assert static.points.shape == (1, 3, 3)  # one frame
    with pytest.raises(DataError, match="animated points"):
        Marker("m", np.zeros((5, 3)), times=np.arange(4.0))
    with pytest.raises(DataError, match="kind"):
        Marker("m", np.zeros((3, 3)), kind="mesh")
    with pytest.raises(DataError, match="at least 2 points"):
        Marker("m", np.zeros((1, 3)), kind="line")
    with pytest.raises(DataError, match="radius"):
        Marker("m", np.zeros((3, 3)), radius=0.0)
