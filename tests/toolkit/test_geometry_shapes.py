"""Coal shapes from sizes, meshes and robot models; collision bodies and their poses."""

import casadi as ca
import coal
import numpy as np
import pinocchio as pin
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from toolkit.errors import GeometryError
from toolkit.geometry import (
    CollisionBody,
    Obstacle,
    bodies_from_robot,
    box,
    capsule,
    convex_hull,
    convex_mesh,
    cylinder,
    prism,
    query,
    shape_vertices,
    sphere,
)

ARM = """<mujoco><worldbody><body name="root"><body name="l1" pos="0.1 0 0">
<joint name="j1" type="hinge" axis="0 0 1"/>
<geom name="cap" type="capsule" fromto="0 0 0 0.5 0 0" size="0.05"/>
<body name="l2" pos="0.5 0 0" euler="0 0 30"><joint name="j2" type="hinge" axis="0 1 0"/>
<geom name="blk" type="box" size="0.1 0.05 0.02" pos="0.2 0.01 0" euler="10 0 20"/>
<geom name="ball" type="sphere" size="0.04" pos="0.4 0 0"/>
</body></body></body></worldbody></mujoco>"""


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: box([0.1, -0.2, 0.3]), r"box size\[1\]"),
        (lambda: box([0.1, 0.2]), "3 entries"),
        (lambda: sphere(0.0), "sphere radius"),
        (lambda: sphere("big"), "sphere radius must be a number"),
        (lambda: capsule(0.1, -1.0), "capsule length"),
        (lambda: cylinder(np.inf, 1.0), "cylinder radius"),
        (lambda: convex_hull(np.zeros((5, 2))), r"expected shape \(m, 3\)"),
        (lambda: convex_hull(np.eye(3)), "at least 4 points"),
        (lambda: convex_hull(np.c_[np.random.rand(6, 2), np.zeros(6)]), "flat|degenerate"),
        (lambda: convex_mesh(trimesh.creation.annulus(0.2, 0.5, 0.1)), "not convex"),
        (lambda: prism(np.random.rand(4, 3)), r"polygon: expected shape \(m, 2\)"),
        (lambda: Obstacle("o", sphere(1.0), [0, 0]), "position must be 3"),
        (lambda: Obstacle("o", sphere(1.0), rotation=2 * np.eye(3)), "not a proper rotation"),
        (lambda: Obstacle("o", "sphere"), "not a Coal geometry"),
    ],
)
def test_bad_shapes_raise_geometry_error_naming_the_problem(make, match):
    with pytest.raises(GeometryError, match=match):
        make()


def test_convex_hull_of_a_non_convex_mesh_is_used_when_allowed():
    ring = trimesh.creation.annulus(0.2, 0.5, 0.1)
    hull = convex_mesh(ring, require_convex=False)
    # the hole is filled: a point at the centre is inside the hull by the outer radius (~0.5)
    d = query(sphere(1e-6), [0, 0, 0], np.eye(3), hull, [0, 0, 0], np.eye(3)).distance
    assert d == pytest.approx(-0.05, abs=2e-3)  # nearest face: the top/bottom cap at 0.05


def test_convex_hull_distances_equal_the_primitive_box():
    half = np.array([0.2, 0.1, 0.3])
    cube = convex_mesh(trimesh.creation.box(2 * half))
    np.testing.assert_allclose(
        np.sort(shape_vertices(cube), axis=0), np.sort(shape_vertices(box(2 * half)), axis=0)
    )
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = rng.normal(size=3) * 0.4
        d1 = query(sphere(0.05), p, np.eye(3), cube, [0, 0, 0], np.eye(3)).distance
        d2 = query(sphere(0.05), p, np.eye(3), box(2 * half), [0, 0, 0], np.eye(3)).distance
        assert d1 == pytest.approx(d2, abs=1e-8)


class _StubRobot:
    """Minimal stand-in for toolkit.robot.model.Robot: casadi FK written out for the ARM model."""

    def __init__(self, path):
        self.model = pin.buildModelFromMJCF(path)
        self.collision_model = pin.buildGeomFromMJCF(self.model, path, pin.GeometryType.COLLISION)
        self.nq = self.model.nq

    def _placement(self, joint, q):
        if joint == 0:
            return ca.DM.zeros(3), ca.DM.eye(3)
        p, R = self._placement(self.model.parents[joint], q)
        M = self.model.jointPlacements[joint]
        p = p + R @ ca.DM(M.translation)
        R = R @ ca.DM(M.rotation)
        jm = self.model.joints[joint]
        name = jm.shortname()
        axis = np.eye(3)["XYZ".index(name[-1])] if name[-2:-1] == "R" else jm.extract().axis
        K = ca.DM(pin.skew(axis))
        a = q[self.model.joints[joint].idx_q]
        return p, R @ (ca.DM.eye(3) + ca.sin(a) * K + (1 - ca.cos(a)) * K @ K)

    def _frame(self, name, q):
        f = self.model.frames[self.model.getFrameId(name)]
        p, R = self._placement(f.parentJoint, q)
        return p + R @ ca.DM(f.placement.translation), R @ ca.DM(f.placement.rotation)

    def frame_position(self, name, q):
        return self._frame(name, q)[0]

    def frame_rotation(self, name, q):
        return self._frame(name, q)[1]


def test_bodies_from_robot_reproduce_pinocchio_geometry_placements(tmp_path):
    path = tmp_path / "arm.xml"
    path.write_text(ARM)
    robot = _StubRobot(str(path))
    bodies = bodies_from_robot(robot)
    assert [b.name for b in bodies] == ["cap", "blk", "ball"]
    data, gdata = robot.model.createData(), robot.collision_model.createData()
    for q in np.random.default_rng(1).uniform(-2, 2, size=(5, robot.nq)):
        pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata, q)
        for i, b in enumerate(bodies):
            p, R = b.pose_numeric(q)
            np.testing.assert_allclose(p, gdata.oMg[i].translation, atol=1e-12)
            np.testing.assert_allclose(R, gdata.oMg[i].rotation, atol=1e-12)
    with pytest.raises(GeometryError, match="unknown collision geometry.*nope"):
        bodies_from_robot(robot, ["cap", "nope"])


def test_collision_body_rejects_poses_of_the_wrong_shape():
    body = CollisionBody("b", sphere(0.1), lambda q: (q[:3], ca.SX.eye(2)), nq=3)
    with pytest.raises(GeometryError, match=r"R \(3, 3\)"):
        body.pose_function()


def test_bodies_of_a_robot_loaded_from_mjcf_sit_where_pinocchio_places_its_geometries(arm3):
    bodies = bodies_from_robot(arm3)
    names = [o.name for o in arm3.collision_model.geometryObjects]
    assert [b.name for b in bodies] == names
    data, gdata = arm3.model.createData(), arm3.collision_model.createData()
    for _ in range(5):
        q = arm3.random_configuration()
        pin.updateGeometryPlacements(arm3.model, data, arm3.collision_model, gdata, q)
        for i, b in enumerate(bodies):
            p, R = b.pose_numeric(q)
            np.testing.assert_allclose(p, gdata.oMg[i].translation, atol=1e-12)
            np.testing.assert_allclose(R, gdata.oMg[i].rotation, atol=1e-12)


def test_planar_footprint_returns_what_planar_box_was_given_and_refuses_other_shapes():
    ob = Obstacle.planar_box("b", [0.3, -0.2], [0.1, 0.06], yaw=0.4)
    center, half, yaw = ob.planar_footprint()
    np.testing.assert_allclose(center, [0.3, -0.2])
    np.testing.assert_allclose(half, [0.05, 0.03])
    assert yaw == pytest.approx(0.4)
    # the footprint's corners are where Coal's box vertices are (seen from above)
    c, s = np.cos(yaw), np.sin(yaw)
    corner = center + np.array([[c, -s], [s, c]]) @ half
    assert np.min(np.linalg.norm(ob.vertices()[:, :2] - corner, axis=1)) < 1e-12
    with pytest.raises(GeometryError, match="box shape"):
        Obstacle("s", coal.Sphere(0.1)).planar_footprint()
    tilted = Obstacle(
        "t", coal.Box(0.1, 0.1, 0.1), rotation=Rotation.from_euler("x", 0.3).as_matrix()
    )
    with pytest.raises(GeometryError, match="not upright"):
        tilted.planar_footprint()
