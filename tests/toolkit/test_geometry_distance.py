"""Signed distances through Coal: casadi callbacks, gradients and Hessians, robot links."""

import importlib.metadata
from pathlib import Path

import casadi as ca
import mujoco
import numpy as np
import pinocchio as pin
import pytest

from toolkit.errors import GeometryError
from toolkit.geometry import (
    CollisionBody,
    Obstacle,
    SignedDistanceCallback,
    audit_trajectory,
    bodies_from_robot,
    box,
    capsule,
    convex_hull,
    cylinder,
    disk_polygon,
    distance_function,
    query,
    sphere,
)
from toolkit.solve import solve

RNG = np.random.default_rng(3)
CONVEX = convex_hull(RNG.normal(size=(14, 3)) * 0.15)


def _rot(rx, ry, rz):
    def r(a, i, j):
        R = np.eye(3)
        c, s = np.cos(a), np.sin(a)
        R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
        return R

    return r(rz, 0, 1) @ r(ry, 2, 0) @ r(rx, 1, 2)


def _free_body(shape, name="body"):
    """Body with q = (x, y, z, rx, ry, rz): translation plus XYZ Euler angles."""

    def pose(q):
        def r(a, i, j):
            R = ca.SX.eye(3) if isinstance(q, ca.SX) else ca.MX.eye(3)
            c, s = ca.cos(a), ca.sin(a)
            R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
            return R

        return q[:3], r(q[5], 0, 1) @ r(q[4], 2, 0) @ r(q[3], 1, 2)

    return CollisionBody(name, shape, pose, nq=6)


PAIRS = {
    "box-sphere": (box([0.3, 0.2, 0.4]), sphere(0.12)),
    "sphere-box": (sphere(0.1), box([0.3, 0.2, 0.4])),
    "capsule-box": (capsule(0.05, 0.3), box([0.3, 0.25, 0.2])),
    "cylinder-convex": (cylinder(0.08, 0.3), CONVEX),
    "convex-convex": (CONVEX, convex_hull(RNG.normal(size=(10, 3)) * 0.12)),
    "sphere-capsule": (sphere(0.1), capsule(0.06, 0.4)),
}
OBSTACLE_POSE = (np.array([0.05, -0.02, 0.03]), _rot(0.2, -0.3, 0.4))
# separated (far) and penetrating (centres close) configurations of the body
CONFIGS = {
    "separated": np.array([0.55, 0.12, -0.08, 0.3, -0.2, 0.5]),
    "penetrating": np.array([0.09, 0.04, 0.05, 0.3, -0.2, 0.5]),
}


def _fd_gradient(f, q, h=1e-6):
    return np.array([(float(f(q + h * e)) - float(f(q - h * e))) / (2 * h) for e in np.eye(len(q))])


@pytest.mark.parametrize("pair", list(PAIRS))
@pytest.mark.parametrize("where", list(CONFIGS))
def test_distance_gradient_matches_finite_differences(pair, where):
    s1, s2 = PAIRS[pair]
    body = _free_body(s1)
    obstacle = Obstacle("obs", s2, *OBSTACLE_POSE)
    f = distance_function(body, obstacle)
    q = ca.MX.sym("q", 6)
    grad = ca.Function("g", [q], [ca.gradient(f(q), q)])
    q0 = CONFIGS[where]
    d0 = float(f(q0))
    assert (d0 > 0.02) if where == "separated" else (d0 < -0.02)
    g = np.asarray(grad(q0)).ravel()
    fd = _fd_gradient(f, q0)
    assert np.linalg.norm(g) > 0.5
    np.testing.assert_allclose(g, fd, atol=2e-7)


@pytest.mark.parametrize("where", list(CONFIGS))
def test_fd_hessian_of_sphere_sphere_callback_matches_analytic_curvature(where):
    body = _free_body(sphere(0.1))
    obstacle = Obstacle("ball", sphere(0.15), [0.0, 0.0, 0.0])
    f = distance_function(body, obstacle, hessian="fd")
    q = ca.MX.sym("q", 6)
    H = ca.Function("H", [q], [ca.hessian(f(q), q)[0]])
    q0 = CONFIGS[where]
    c = q0[:3]
    r = np.linalg.norm(c)
    exact = (np.eye(3) - np.outer(c, c) / r**2) / r  # Hessian of |c| - r1 - r2
    Hq = np.asarray(H(q0))
    np.testing.assert_allclose(Hq[:3, :3], exact, atol=1e-5)
    np.testing.assert_allclose(Hq[3:, :], 0.0, atol=1e-5)  # rotating a sphere changes nothing


def test_fd_hessian_matches_finite_differences_of_the_exact_gradient():
    s1, s2 = PAIRS["capsule-box"]
    body = _free_body(s1)
    obstacle = Obstacle("obs", s2, *OBSTACLE_POSE)
    q = ca.MX.sym("q", 6)
    f = distance_function(body, obstacle, hessian="fd")
    gH = ca.Function("gH", [q], [ca.gradient(f(q), q), ca.hessian(f(q), q)[0]])
    for q0 in CONFIGS.values():
        H = np.asarray(gH(q0)[1])
        h = 1e-5
        fd = np.column_stack(
            [
                (np.asarray(gH(q0 + h * e)[0]) - np.asarray(gH(q0 - h * e)[0])).ravel() / (2 * h)
                for e in np.eye(6)
            ]
        )
        np.testing.assert_allclose(H, 0.5 * (fd + fd.T), atol=1e-4)


def test_penetration_gives_negative_distance_equal_to_overlap_depth():
    r = query(sphere(0.2), [0, 0, 0], np.eye(3), box([1.0, 1.0, 1.0]), [0.6, 0, 0], np.eye(3))
    assert r.distance == pytest.approx(-(0.2 - 0.1))
    np.testing.assert_allclose(r.point2 - r.point1, r.distance * r.normal, atol=1e-12)
    body = CollisionBody.planar_point("ball", sphere(0.2), nq=2)
    f = distance_function(body, Obstacle("wall", box([1.0, 1.0, 1.0]), [0.6, 0.0, 0.0]))
    assert float(f([0.0, 0.0])) == pytest.approx(-0.1)
    assert float(f([-0.5, 0.0])) == pytest.approx(0.4)


def test_body_to_body_distance_gradient_matches_finite_differences():
    b1 = CollisionBody.planar_point("a", box([0.2, 0.1, 0.5]), (0, 1), 2, nq=6)
    b2 = CollisionBody.planar_point("b", capsule(0.05, 0.3), (3, 4), 5, nq=6)
    f = distance_function(b1, b2)
    q = ca.MX.sym("q", 6)
    grad = ca.Function("g", [q], [ca.gradient(f(q), q)])
    for q0 in ([0, 0, 0.3, 0.3, 0.1, 0.2], [0, 0, 0.3, 0.08, 0.02, 0.2]):
        q0 = np.array(q0, dtype=float)
        np.testing.assert_allclose(np.asarray(grad(q0)).ravel(), _fd_gradient(f, q0), atol=2e-7)
    assert float(f([0, 0, 0.3, 0.08, 0.02, 0.2])) < 0


def test_callback_drives_ipopt_to_a_contact_on_the_obstacle_surface():
    body = CollisionBody.planar_point("p", sphere(0.05), nq=2)
    obstacle = Obstacle.planar_box("sq", [0.0, 0.0], [0.4, 0.4])
    f = distance_function(body, obstacle)
    q = ca.MX.sym("q", 2)
    target = np.array([0.1, 0.05])  # inside the obstacle: the nearest admissible point is outside
    nlp = {"x": q, "f": ca.sumsqr(q - target), "g": f(q)}
    solver = ca.nlpsol("s", "ipopt", nlp, {"print_time": False, "ipopt.print_level": 0})
    sol = solver(x0=[0.5, 0.3], lbg=0.0, ubg=np.inf)
    assert solver.stats()["success"]
    np.testing.assert_allclose(np.asarray(sol["x"]).ravel(), [0.25, 0.05], atol=1e-6)


def test_callback_rejects_meshes_bad_modes_and_non_coal_shapes():
    with pytest.raises(GeometryError, match="hessian"):
        SignedDistanceCallback(sphere(1.0), sphere(1.0), hessian="exact")
    with pytest.raises(GeometryError, match="not a Coal geometry"):
        SignedDistanceCallback(sphere(1.0), "box")
    with pytest.raises(GeometryError, match="Obstacle or CollisionBody"):
        distance_function(CollisionBody.planar_point("p", sphere(0.1)), sphere(1.0))


def test_kinematic_hessian_is_the_pose_gradient_times_the_kinematic_curvature():
    from toolkit.geometry import pose_gradient
    from toolkit.geometry.distance import pose_vector

    s1, s2 = PAIRS["capsule-box"]
    body = _free_body(s1)
    obstacle = Obstacle("obs", s2, *OBSTACLE_POSE)
    q = ca.MX.sym("q", 6)
    f = distance_function(body, obstacle, hessian="kinematic")
    H = ca.Function("H", [q], [ca.hessian(f(q), q)[0]])
    p, R = body.pose_function()(q)
    for q0 in CONFIGS.values():
        P, Rn = body.pose_numeric(q0)
        r = query(s1, P, Rn, s2, *OBSTACLE_POSE)
        g = pose_gradient(r, P, Rn, *OBSTACLE_POSE)[:12]  # the body's 12 pose entries
        curv = ca.Function("c", [q], [ca.hessian(ca.dot(ca.DM(g), pose_vector(p, R)), q)[0]])
        Hk = np.asarray(H(q0))
        np.testing.assert_allclose(Hk, np.asarray(curv(q0)), atol=1e-10)
        assert np.abs(Hk).max() > 1e-2  # rotations curve the pose: the term is not trivially 0


@pytest.mark.parametrize(
    "q0, offset, sign",
    [([0.3, 0.5, -0.4], [0.1, 0.2, 0.0], 1), ([0.9, -0.2, 0.6], [0.05, 0.06, 0.0], -1)],
)
def test_link_distance_gradient_is_n_transpose_point_jacobian_and_matches_fd(
    arm3, q0, offset, sign
):
    (link,) = bodies_from_robot(arm3, ["link3"])
    q0 = np.array(q0)
    centre, _ = link.pose_numeric(q0)
    # a tall post next to link3 (separated) or overlapping it (penetration)
    obstacle = Obstacle("post", box([0.1, 0.1, 1.0]), centre + offset)
    f = distance_function(link, obstacle)
    assert sign * float(f(q0)) > 0.01
    q = ca.MX.sym("q", arm3.nq)
    grad = np.asarray(ca.Function("g", [q], [ca.gradient(f(q), q)])(q0)).ravel()
    fd = np.array([(float(f(q0 + 1e-6 * e)) - float(f(q0 - 1e-6 * e))) / 2e-6 for e in np.eye(3)])
    np.testing.assert_allclose(grad, fd, atol=1e-7)
    # ∂d/∂q = nᵀ(J_p2 − J_p1) with J_p2 = 0 (fixed obstacle), J_p1 the point Jacobian at w1
    P, Rb = link.pose_numeric(q0)
    r = query(link.shape, P, Rb, obstacle.shape, obstacle.position, obstacle.rotation)
    model, data = arm3.model, arm3.model.createData()
    jid = arm3.collision_model.geometryObjects[arm3.collision_model.getGeometryId("link3")]
    jid = jid.parentJoint
    pin.computeJointJacobians(model, data, q0)
    J = pin.getJointJacobian(model, data, jid, pin.LOCAL_WORLD_ALIGNED)
    Jp = J[:3] - pin.skew(r.point1 - data.oMi[jid].translation) @ J[3:]
    np.testing.assert_allclose(grad, -r.normal @ Jp, atol=1e-10)


def test_disk_passes_the_square_with_the_coal_signed_distance_callback(passage):
    # Problem expressions are SX and cannot call a Callback, so this builds the same implicit
    # Euler NLP by hand (MX) with the Coal distance on every node.
    body = CollisionBody.planar_point("disk", sphere(passage.RADIUS), nq=2)
    dist = distance_function(body, passage.OBSTACLE).map(passage.N)
    X = ca.MX.sym("X", 2, passage.N + 1)
    U = ca.MX.sym("U", 2, passage.N)
    h = passage.T / passage.N
    g = [
        X[:, 0] - passage.A,
        ca.vec(X[:, 1:] - X[:, :-1] - h * U),
        X[:, passage.N] - passage.B,
        dist(X[:, 1:]).T,
    ]
    lbg = np.r_[np.zeros(2 + 2 * passage.N + 2), np.full(passage.N, passage.MARGIN)]
    ubg = np.r_[np.zeros(2 + 2 * passage.N + 2), np.full(passage.N, np.inf)]
    nlp = {"x": ca.vertcat(ca.vec(X), ca.vec(U)), "f": h * ca.sumsqr(U), "g": ca.vertcat(*g)}
    solver = ca.nlpsol("s", "ipopt", nlp, {"print_time": False, "ipopt.print_level": 0})
    x0 = np.r_[passage.guess_path().ravel(), np.zeros(2 * passage.N)]
    bounds = np.r_[np.full(2 * (passage.N + 1), np.inf), np.full(2 * passage.N, 4.0)]
    sol = solver(x0=x0, lbx=-bounds, ubx=bounds, lbg=lbg, ubg=ubg)
    assert solver.stats()["success"]
    q = np.asarray(sol["x"]).ravel()[: 2 * (passage.N + 1)].reshape(passage.N + 1, 2)
    report = audit_trajectory(
        [body], [passage.OBSTACLE], np.linspace(0, passage.T, passage.N + 1), q, factor=10
    )
    assert 0.0 <= report.min_distance < passage.MARGIN + 1e-3
    # same optimum as the analytic formulation (the same distance, computed two ways)
    prob, ph, pos = passage.point_problem()
    ph.path(passage.MARGIN - disk_polygon(pos, passage.RADIUS, passage.SQUARE))
    plan = solve(prob, guess={"pos": passage.guess_path()})
    np.testing.assert_allclose(q, plan.x("pos"), atol=1e-4)
    assert float(sol["f"]) == pytest.approx(plan.stats["objective"], rel=1e-5)


# ----------------------------------------------------------------------------- model geometry


def _mujoco_distance(m, d, g1: int, g2: int) -> float:
    return mujoco.mj_geomDistance(m, d, g1, g2, 10.0, np.zeros(6))


def test_panda_link_hulls_and_finger_boxes_from_the_model_match_mujoco_geom_distances():
    """Coal bodies from the panda scene's own collision geoms vs mj_geomDistance, at random
    joint poses with a free block placed near a link (separated and penetrating)."""
    from toolkit.robot.model import Robot
    from toolkit.robot.urdf_scene import urdf_to_mujoco

    share = Path(
        importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share")
    )
    urdf = share / "example-robot-data/robots/panda_description/urdf/panda.urdf"
    scene = urdf_to_mujoco(
        urdf, [share], lock_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )
    scene.add_box("block", [0.08, 0.12, 0.2], [0.5, 0.0, 0.3], mass=1.0)
    robot = Robot.from_mjcf(scene.spec)
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    bodies = {b.name: b for b in bodies_from_robot(robot)}
    block = bodies.pop("block")
    assert {type(b.shape).__name__ for b in bodies.values()} == {"Convex", "Box"}
    rng, gaps = np.random.default_rng(5), []
    for k in range(6):
        qpos = m.qpos0.copy()
        qpos[:7] = rng.uniform(m.jnt_range[:7, 0], m.jnt_range[:7, 1])
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        near = m.geom(sorted(bodies)[1 + k]).id  # a different link each time
        qpos[7:10] = d.geom_xpos[near] + rng.uniform(-0.08, 0.08, 3)
        quat = rng.normal(size=4)
        qpos[10:14] = quat / np.linalg.norm(quat)
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        q = robot.q_from_qpos(qpos)
        p2, R2 = block.pose_numeric(q)
        for name, body in bodies.items():
            p1, R1 = body.pose_numeric(q)
            ours = query(body.shape, p1, R1, block.shape, p2, R2).distance
            theirs = _mujoco_distance(m, d, m.geom(name).id, m.geom("block").id)
            assert ours == pytest.approx(theirs, abs=1e-6), (k, name)
            gaps.append(ours)
    assert min(gaps) < 0 < max(gaps)  # both penetrating and separated pairs were compared


def test_capsules_and_the_floor_half_space_of_an_mjcf_robot_match_mujoco_geom_distances(arm3):
    m, d = arm3.mj_model, mujoco.MjData(arm3.mj_model)
    bodies = {b.name: b for b in bodies_from_robot(arm3)}
    floor = bodies.pop("floor")
    assert type(floor.shape).__name__ == "Halfspace"
    rng = np.random.default_rng(1)
    for _ in range(4):
        q = rng.uniform(-2, 2, 3)
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        for name in ("link1", "link2", "link3"):
            for other in ("link3", "floor") if name != "link3" else ("floor",):
                b2 = floor if other == "floor" else bodies[other]
                p1, R1 = bodies[name].pose_numeric(q)
                p2, R2 = b2.pose_numeric(q)
                ours = query(bodies[name].shape, p1, R1, b2.shape, p2, R2).distance
                theirs = _mujoco_distance(m, d, m.geom(name).id, m.geom(other).id)
                assert ours == pytest.approx(theirs, abs=1e-9), (name, other)


def test_recentred_and_scaled_obj_and_stl_mesh_hulls_match_mujoco_geom_distances():
    """The corpus' mesh robot (MuJoCo moves mesh vertices to their inertial frame) + a box."""
    from toolkit.robot.model import Robot

    path = Path(__file__).resolve().parent / "data" / "models" / "good" / "meshdir.xml"
    spec = mujoco.MjSpec.from_file(str(path))
    spec.worldbody.add_geom(name="post", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.3],
                            pos=[0.18, 0.05, 0.5], quat=[0.9, 0.0, 0.1, 0.4])  # fmt: skip
    robot = Robot.from_mjcf(spec)
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    bodies = {b.name: b for b in bodies_from_robot(robot)}
    post, rng, gaps = bodies.pop("post"), np.random.default_rng(2), []
    for _ in range(8):
        q = rng.uniform(-1, 1, 2)
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        for name, body in bodies.items():
            (p1, R1), (p2, R2) = body.pose_numeric(q), post.pose_numeric(q)
            ours = query(body.shape, p1, R1, post.shape, p2, R2).distance
            theirs = _mujoco_distance(m, d, m.geom(name).id, m.geom("post").id)
            assert ours == pytest.approx(theirs, abs=1e-6)
            gaps.append(ours)
    assert min(gaps) < 0 < max(gaps)
