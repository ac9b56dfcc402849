from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from toolkit.geometry import Obstacle, bodies_from_robot, box, distance_function, query
from toolkit.robot.model import Robot

ARM3 = Path(__file__).resolve().parents[2] / "models" / "arm3" / "scene.xml"


@pytest.fixture(scope="module")
def robot():
    return Robot.from_mjcf(str(ARM3))


def test_robot_collision_bodies_sit_where_pinocchio_places_the_geometries(robot):
    bodies = bodies_from_robot(robot)
    names = [o.name for o in robot.collision_model.geometryObjects]
    assert [b.name for b in bodies] == names
    data, gdata = robot.model.createData(), robot.collision_model.createData()
    for _ in range(5):
        q = robot.random_configuration()
        pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata, q)
        for i, b in enumerate(bodies):
            p, R = b.pose_numeric(q)
            np.testing.assert_allclose(p, gdata.oMg[i].translation, atol=1e-12)
            np.testing.assert_allclose(R, gdata.oMg[i].rotation, atol=1e-12)


@pytest.mark.parametrize(
    "q0, offset, sign",
    [([0.3, 0.5, -0.4], [0.1, 0.2, 0.0], 1), ([0.9, -0.2, 0.6], [0.05, 0.06, 0.0], -1)],
)
def test_link_distance_gradient_is_n_transpose_point_jacobian_and_matches_fd(
    robot, q0, offset, sign
):
    (link,) = bodies_from_robot(robot, ["link3"])
    q0 = np.array(q0)
    centre, _ = link.pose_numeric(q0)
    # a tall post next to link3 (separated) or overlapping it (penetration)
    obstacle = Obstacle("post", box([0.1, 0.1, 1.0]), centre + offset)
    f = distance_function(link, obstacle)
    assert sign * float(f(q0)) > 0.01
    q = ca.MX.sym("q", robot.nq)
    grad = np.asarray(ca.Function("g", [q], [ca.gradient(f(q), q)])(q0)).ravel()
    fd = np.array([(float(f(q0 + 1e-6 * e)) - float(f(q0 - 1e-6 * e))) / 2e-6 for e in np.eye(3)])
    np.testing.assert_allclose(grad, fd, atol=1e-7)
    # ∂d/∂q = nᵀ(J_p2 − J_p1) with J_p2 = 0 (fixed obstacle), J_p1 the point Jacobian at w1
    P, Rb = link.pose_numeric(q0)
    r = query(link.shape, P, Rb, obstacle.shape, obstacle.position, obstacle.rotation)
    model, data = robot.model, robot.model.createData()
    jid = robot.collision_model.geometryObjects[robot.collision_model.getGeometryId("link3")]
    jid = jid.parentJoint
    pin.computeJointJacobians(model, data, q0)
    J = pin.getJointJacobian(model, data, jid, pin.LOCAL_WORLD_ALIGNED)
    Jp = J[:3] - pin.skew(r.point1 - data.oMi[jid].translation) @ J[3:]
    np.testing.assert_allclose(grad, -r.normal @ Jp, atol=1e-10)
