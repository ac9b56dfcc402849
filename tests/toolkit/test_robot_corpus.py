"""The corpus in tests/toolkit/data/models: MJCF features load like MuJoCo, bad files refused."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import mujoco
import numpy as np
import pinocchio as pin
import pytest

from toolkit.errors import ModelError
from toolkit.robot.coordinates import velocity_map, velocity_map_rate
from toolkit.robot.model import Robot

DATA = Path(__file__).resolve().parent / "data" / "models"
GOOD = sorted((DATA / "good").glob("*.xml"))

BAD = {
    "nan_mass.xml": r"<geom name='g'> mass='nan' is not finite",
    "inf_pos.xml": r"<body name='far'> pos='inf 0 0' is not finite",
    "huge_mass.xml": r"mass \[kg\] of body 'heavy' is \[1e\+30\]",
    "zero_mass_chain.xml": r"(?s)zero_mass_chain.xml.*mass and inertia of moving.*'ghost1'",
    "not_positive_inertia.xml": r"(?s)not_positive_inertia.xml.*eigenvalues.*'bad_inertia'",
    "triangle.xml": r"(?s)triangle.xml.*A \+ B >= C.*'flat'",
    "missing_include.xml": r"missing_include.xml.*no_such_file.xml",
    "missing_mesh.xml": r"missing_mesh.xml.*ghost.stl",
    "malformed.xml": r"malformed.xml is not valid XML: mismatched tag",
    "spatial_tendon.xml": r"spatial tendons .*\['string'\] \(ignore=\('tendon',\)",
    "ball_spring.xml": r"ball/free joint springs.*\['swivel'\] \(ignore=\('stiffness',\)",
    "muscle.xml": r"muscles.*\['biceps'\] \(ignore=\('actuator',\)",
    "site_actuator.xml": r"site, body, crank transmissions.*\['push'\]",
    "hfield.xml": r"height-field or SDF geoms \['ground'\] \(ignore=\('hfield',\)",
    "mocap.xml": r"mocap bodies.*\['target'\] \(ignore=\('mocap',\)",
    "nan_inertia.urdf": r"nan_inertia.urdf: <inertia> ixx='nan' is not finite",
    "zero_mass_chain.urdf": r"zero_mass_chain.urdf: joint 'j1' moves bodies without mass",
    "negative_mass.urdf": r"negative_mass.urdf: body of joint 'j1': negative mass -2 kg",
    "triangle.urdf": r"triangle.urdf: body of joint 'j1'.*triangle inequality",
}


def random_state(m: mujoco.MjModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    d = mujoco.MjData(m)
    d.qpos[:] = m.qpos0 + 0.4 * rng.normal(size=m.nq)
    mujoco.mj_normalizeQuat(m, d.qpos)
    return d.qpos.copy(), rng.uniform(-1, 1, m.nv)


def symbolic(robot: Robot, name: str, *sizes: int) -> ca.Function:
    """A robot method traced with casadi symbols into a Function (numbers through symbols)."""
    syms = [ca.SX.sym(f"x{k}", n) for k, n in enumerate(sizes)]
    return ca.Function(name, syms, [getattr(robot, name)(*syms)])


def assert_agrees_with_mujoco(robot: Robot, seed: int = 0) -> None:
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    rng = np.random.default_rng(seed)
    M_sym = symbolic(robot, "mass_matrix", robot.nq)
    rnea_sym = symbolic(robot, "rnea", robot.nq, robot.nv, robot.nv)
    bodies, zero = list(range(1, m.nbody)), np.zeros(robot.nv)
    for _ in range(3):
        qpos, qvel = random_state(m, rng)
        d.qpos[:], d.qvel[:] = qpos, qvel
        mujoco.mj_forward(m, d)
        q, v = robot.q_from_qpos(qpos), robot.v_from_qvel(qpos, qvel)
        T, rate = velocity_map(m, qpos), velocity_map_rate(m, qpos, qvel)
        for b in bodies:
            X = robot.frame_placement(m.body(b).name, q)
            assert np.abs(X[:3, 3] - d.xpos[b]).max() < 1e-10
            assert np.abs(X[:3, :3] - d.xmat[b].reshape(3, 3)).max() < 1e-10
        M_ref = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M_ref)
        scale = max(np.abs(M_ref).max(), np.abs(d.qfrc_bias).max())
        for M in (robot.mass_matrix(q), np.array(M_sym(q))):
            assert np.abs(T.T @ M @ T - M_ref).max() < 1e-8 * scale
        passive = robot.passive_force(q, v)
        assert np.abs(T.T @ passive - d.qfrc_passive).max() < 1e-10 * max(1.0, scale)
        for tau in (robot.rnea(q, v, zero), np.array(rnea_sym(q, v, zero)).ravel()):
            bias = T.T @ (tau + passive + robot.mass_matrix(q) @ rate)
            assert np.abs(bias - d.qfrc_bias).max() < 1e-8 * scale


@pytest.mark.parametrize("path", GOOD, ids=lambda p: p.stem)
def test_every_good_corpus_file_loads_complete_and_agrees_with_mujoco(path):
    robot = Robot.from_mjcf(path)
    m = robot.mj_model
    assert (robot.nq, robot.nv) == (m.nq, m.nv)
    body_frames = {f.name for f in robot.model.frames if f.type == pin.FrameType.BODY}
    assert {m.body(b).name for b in range(1, m.nbody)} <= body_frames
    assert_agrees_with_mujoco(robot)


def test_the_corpus_covers_the_mjcf_features_it_claims():
    text = {p.stem: p.read_text() for p in GOOD}
    for stem, words in {
        "includes": ["<include", "material="],
        "childclass": ["childclass=", "<default class"],
        "meshdir": ["meshdir=", 'type="mesh"'],
        "assetdir": ["assetdir=", "autolimits"],
        "frames": ["<frame"],
        "replicate": ["<replicate"],
        "degrees": ['angle="degree"', "eulerseq"],
        "fromto": ["fromto="],
        "joint_ref": ["ref="],
        "free_ball": ["<freejoint", 'type="ball"'],
        "flags": ['gravity="disable"', 'damper="disable"'],
        "spring": ["stiffness=", "springref="],
        "fixed_tendon": ["<fixed"],
        "joint_equality": ["<equality><joint"],
        "couplings": [
            "frictionloss=",
            "<fixed",
            "springlength=",
            "<connect",
            "<weld",
            "polycoef=",
            "<position",
            "<velocity",
            "biastype=",
            "actuatorfrcrange=",
        ],
    }.items():
        assert all(w in text[stem] for w in words), stem


def test_pinocchios_own_parser_refuses_the_included_materials_that_mujoco_resolves():
    with pytest.raises(Exception, match="material grid|No such node"):
        pin.buildModelFromMJCF(str(DATA / "good" / "includes.xml"))
    assert Robot.from_mjcf(DATA / "good" / "includes.xml").mj_model.ngeom == 3


def test_disabled_gravity_and_damping_are_left_out_of_the_robot_model():
    robot = Robot.from_mjcf(DATA / "good" / "flags.xml")
    assert np.all(robot.model.gravity.linear == 0) and np.all(robot.model.damping == 0)
    assert np.allclose(robot.rnea([0.3], [1.0], [0.0]), 0.0)


def test_joint_ref_puts_the_body_at_its_modelled_pose_when_qpos_equals_ref():
    robot = Robot.from_mjcf(DATA / "good" / "joint_ref.xml")
    m = robot.mj_model
    assert np.allclose(m.qpos0, [0.7, -0.1, 0.2])
    X = robot.frame_placement("b", m.qpos0)
    assert np.allclose(X[:3, 3], [0.3, 0, 1], atol=1e-12)  # body pos, unrotated
    assert np.allclose(X[:3, :3], np.eye(3), atol=1e-12)


def test_free_and_ball_coordinates_convert_both_ways():
    robot = Robot.from_mjcf(DATA / "good" / "free_ball.xml")
    m = robot.mj_model
    qpos, qvel = random_state(m, np.random.default_rng(3))
    q = robot.q_from_qpos(qpos)
    assert np.allclose(q[3:7], np.r_[qpos[4:7], qpos[3]])  # x, y, z, w
    assert np.allclose(robot.qpos_from_q(q), qpos)
    v = robot.v_from_qvel(qpos, qvel)
    R = pin.Quaternion(*qpos[3:7]).normalized().matrix()
    assert np.allclose(v[:3], R.T @ qvel[:3]) and np.allclose(v[3:], qvel[3:])
    assert np.allclose(robot.qvel_from_v(qpos, v), qvel)


@pytest.mark.parametrize("name", sorted(BAD))
def test_every_bad_corpus_file_is_refused_with_a_message_naming_the_problem(name):
    path = DATA / "bad" / name
    load = Robot.from_urdf if path.suffix == ".urdf" else Robot.from_mjcf
    with pytest.raises(ModelError, match=BAD[name]):
        load(path)


def test_ignored_parts_load_with_a_warning_naming_them():
    with pytest.warns(UserWarning, match=r"ignores spatial tendons .*\['string'\]"):
        robot = Robot.from_mjcf(DATA / "bad" / "spatial_tendon.xml", ignore=("tendon",))
    assert robot.nv == 1 and "string" in repr(robot) and robot.tendons == []
    with pytest.warns(UserWarning, match="height-field"):
        robot = Robot.from_mjcf(DATA / "bad" / "hfield.xml", ignore=("hfield",))
    assert [g.name for g in robot.collision_model.geometryObjects] == ["b_geom0"]
    with pytest.raises(ModelError, match="unknown ignore key"):
        Robot.from_mjcf(DATA / "bad" / "spatial_tendon.xml", ignore=("tendons",))


def test_repr_names_the_source_sizes_and_joints():
    text = repr(Robot.from_mjcf(DATA / "good" / "childclass.xml"))
    assert "childclass.xml" in text and "nq=3, nv=3" in text and "pitch2" in text
