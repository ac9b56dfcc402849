"""Reach model: the arm3 MJCF with the scenario's boxes, checked against MuJoCo and Coal."""

import dataclasses

import coal
import mujoco
import numpy as np
import pytest

from tasks.reach import SCENARIOS, load_model
from tasks.reach.model import EE, LINKS, ee_positions, scene_xml
from tasks.reach.scenarios import standing_box
from toolkit.errors import ProblemError
from toolkit.geometry.capsule_box import capsule_box_2d
from toolkit.geometry.distance import query
from toolkit.geometry.shapes import Obstacle, box, capsule, rot_z, sphere

SCENARIO = SCENARIOS["two_boxes"]


@pytest.fixture(scope="module")
def model():
    return load_model(SCENARIO)


def _geom(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)


def _mujoco_distances(model, q):
    """MuJoCo's geom distances (links x obstacles) at q [m]."""
    m = model.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    ft = np.zeros(6)
    return np.array(
        [
            [mujoco.mj_geomDistance(m, d, _geom(m, lk), _geom(m, ob.name), 10.0, ft)
             for ob in SCENARIO.obstacles]
            for lk in LINKS
        ]
    )  # fmt: skip


def test_capsule_box_distance_equals_coal_in_separation_and_in_penetration():
    rng = np.random.default_rng(3)
    n_pen = 0
    for _ in range(300):
        a = rng.uniform(-0.4, 0.4, 2)
        b = a + rng.uniform(-0.4, 0.4, 2)
        c, th, h, r = (
            rng.uniform(-0.1, 0.1, 2),
            rng.uniform(-1, 1),
            rng.uniform(0.03, 0.15, 2),
            0.03,
        )
        d = float(capsule_box_2d(a, b, r, c, th, h))
        L = np.linalg.norm(b - a)
        z = np.r_[(b - a) / L, 0.0]
        R = np.column_stack([[0, 0, 1.0], np.cross(z, [0, 0, 1.0]), z])
        ref = query(capsule(r, L), np.r_[(a + b) / 2, 0.1], R,
                    box([2 * h[0], 2 * h[1], 0.6]), np.r_[c, 0.1], rot_z(th))  # fmt: skip
        assert d == pytest.approx(ref.distance, abs=1e-8)
        n_pen += d < 0
    assert n_pen > 30  # penetrating cases were exercised


def test_boxes_compiled_by_mujoco_have_the_corners_of_the_scenario_obstacles(model):
    m = model.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    for ob in SCENARIO.obstacles:
        g = _geom(m, ob.name)
        corners = d.geom_xpos[g] + (signs * m.geom_size[g]) @ d.geom_xmat[g].reshape(3, 3).T
        mine = np.asarray(ob.vertices())
        assert np.allclose(np.sort(corners, axis=0), np.sort(mine, axis=0), atol=1e-12)
        assert corners[:, 2].min() == pytest.approx(0.0, abs=1e-12)  # standing on the floor


def test_planner_kinematics_and_masses_equal_mujocos(model):
    m, pin_model = model.mj_model, model.robot.model
    d = mujoco.MjData(m)
    ee = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, EE)
    for q in np.random.default_rng(1).uniform(model.q_lo, model.q_hi, (5, 3)):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        for name in LINKS:  # link frames (hence lengths) as MuJoCo places its bodies
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            np.testing.assert_allclose(model.robot.frame_position(name, q), d.xpos[b], atol=1e-12)
        np.testing.assert_allclose(model.robot.frame_position(EE, q), d.site_xpos[ee], atol=1e-12)
    for i, name in enumerate(LINKS):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        assert pin_model.inertias[pin_model.getJointId(f"j{i + 1}")].mass == pytest.approx(
            m.body_mass[b], rel=1e-12
        )


def test_link_capsules_run_from_joint_to_joint_like_pinocchios_coal_capsules(model):
    m = model.mj_model
    d = mujoco.MjData(m)
    q = np.array([0.4, -1.1, 0.7])
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    ends = [*(d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)] for n in LINKS[1:]),
            d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, EE)]]  # fmt: skip
    for i, ((a, b), lk) in enumerate(zip(model.segments(q), model.links, strict=True)):
        start = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, lk.name)]
        joints = np.array([start[:2], ends[i][:2]])
        ab = np.array([a, b]) if np.allclose(a, joints[0]) else np.array([b, a])  # either way
        np.testing.assert_allclose(ab, joints, atol=1e-12)
        shape = model.bodies[i].shape  # Pinocchio's collision model, parsed on its own
        assert isinstance(shape, coal.Capsule)
        assert shape.radius == pytest.approx(lk.radius, abs=1e-12)
        assert 2 * shape.halfLength == pytest.approx(np.linalg.norm(b - a), abs=1e-12)


def test_torque_bounds_are_where_mujoco_saturates_the_motors(model):
    m = model.mj_model
    d = mujoco.MjData(m)
    d.ctrl[:] = 1e3
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(model.tau_max, d.qfrc_actuator, rtol=1e-12)


def test_planner_distances_equal_mujoco_geom_distances_on_random_configurations(model):
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(20):
        q = rng.uniform(model.q_lo, model.q_hi)
        mj, mine = _mujoco_distances(model, q), model.clearances(q).reshape(len(LINKS), -1)
        sep = mj > 0  # MuJoCo's depth in penetration comes from its collider, skip it
        np.testing.assert_allclose(mine[sep], mj[sep], atol=1e-6)
        checked += sep.sum()
    assert checked > 80


def test_audit_geometry_in_coal_equals_mujoco_geom_distances(model):
    rng = np.random.default_rng(4)
    for q in rng.uniform(model.q_lo, model.q_hi, (10, 3)):
        mj = _mujoco_distances(model, q)
        for i, body in enumerate(model.bodies):
            p, R = body.pose_numeric(q)
            for j, ob in enumerate(model.obstacles):
                if mj[i, j] > 0:
                    ref = query(body.shape, p, R, ob.shape, ob.position, ob.rotation).distance
                    assert ref == pytest.approx(mj[i, j], abs=1e-6)


def test_pairs_left_out_of_the_nlp_never_come_within_the_margin(model):
    kept = set(model.pairs(SCENARIO.margin))
    left_out = [(i, n) for i in range(len(LINKS)) for n in model.boxes if (i, n) not in kept]
    assert left_out == [(0, "obstacle_1")]  # link1 (0.4 m + 0.03 m) vs a box 0.55 m away
    obstacles = {ob.name: ob for ob in model.obstacles}
    qs = np.random.default_rng(5).uniform(model.q_lo, model.q_hi, (300, 3))
    for i, name in left_out:
        body, ob = model.bodies[i], obstacles[name]
        d = [query(body.shape, *body.pose_numeric(q), ob.shape, ob.position, ob.rotation).distance
             for q in qs]  # fmt: skip
        assert min(d) > SCENARIO.margin


def test_ee_positions_follow_mujocos_site_and_start_at_the_planner_start(model):
    q = np.array([SCENARIO.q_start, (0.1, 0.2, 0.3)])
    ee = ee_positions(model.mj_model, q)
    np.testing.assert_allclose(ee[0, :2], model.ee_xy(SCENARIO.q_start), atol=1e-12)
    assert ee[0, 2] == pytest.approx(0.1)  # the arm moves in z = 0.1 m


def test_a_model_refuses_a_scenario_with_other_obstacles(model):
    other = dataclasses.replace(
        SCENARIO, obstacles=(standing_box("elsewhere", (0, 0.5), (0.05, 0.05)),)
    )
    with pytest.raises(ProblemError, match="elsewhere"):
        model.check(other)


def test_scene_refuses_obstacles_that_are_not_boxes_or_reuse_a_geom_name():
    with pytest.raises(ProblemError, match="ball"):
        scene_xml([Obstacle("ball", sphere(0.1), np.r_[0.5, 0.0, 0.1])])
    with pytest.raises(ProblemError, match="link2"):
        scene_xml([standing_box("link2", (0.5, 0.0), (0.05, 0.05))])
