"""casadi rigid-body functions against Pinocchio's numeric algorithms and finite differences."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import casadi as ca
import mujoco
import numpy as np
import pinocchio as pin
import pytest

from toolkit.errors import ModelError
from toolkit.robot.mjcf import unsupported_parts
from toolkit.robot.model import Robot

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-9
N_CONFIGS = 20
#: Scenes in models/ that have no robot joints on purpose (none yet); all others are checked.
SCENES_WITHOUT_JOINTS: set[str] = set()


def sampling_model(model: pin.Model) -> pin.Model:
    """Copy of the model with finite limits so that pin.randomConfiguration works."""
    m = model.copy()
    lo, hi = m.lowerPositionLimit.copy(), m.upperPositionLimit.copy()
    lo[~np.isfinite(lo) | (lo < -1e10)] = -np.pi
    hi[~np.isfinite(hi) | (hi > 1e10)] = np.pi
    m.lowerPositionLimit, m.upperPositionLimit = lo, hi
    return m


def full(M: np.ndarray) -> np.ndarray:
    return np.triu(M) + np.triu(M, 1).T


def scale(x: np.ndarray) -> float:
    return max(1.0, float(np.abs(x).max()))


def assert_matches_pinocchio(robot: Robot, frames: list[str] | None = None, seed: int = 0) -> None:
    """FK, Jacobians, M, RNEA, forward dynamics, integrate and difference on random states."""
    model, data = robot.model, robot.model.createData()
    sampler = sampling_model(model)
    rng = np.random.default_rng(seed)
    pin.seed(seed)  # pin.randomConfiguration uses Pinocchio's own generator
    if frames is None:
        frames = [f.name for f in model.frames if f.type in (pin.BODY, pin.OP_FRAME)]
    for _ in range(N_CONFIGS):
        q = pin.randomConfiguration(sampler)
        q1 = pin.randomConfiguration(sampler)
        v, a, tau = rng.normal(size=(3, model.nv))
        pin.framesForwardKinematics(model, data, q)
        for name in frames:
            fid = robot.frame_id(name)
            assert np.abs(robot.frame_position(name, q) - data.oMf[fid].translation).max() < TOL
            assert np.abs(robot.frame_rotation(name, q) - data.oMf[fid].rotation).max() < TOL
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
            J = np.reshape(J, (6, model.nv))  # Pinocchio returns (6,) for one dof
            assert np.abs(robot.frame_jacobian(name, q) - J).max() < TOL
        M = full(pin.crba(model, data, q))
        assert np.abs(robot.mass_matrix(q) - M).max() < TOL * scale(M)
        passive = robot.passive_force(q, v)  # -damping * v, and MJCF springs
        ref = pin.rnea(model, data, q, v, a) - passive
        assert np.abs(robot.rnea(q, v, a) - ref).max() < TOL * scale(ref)
        acc = pin.aba(model, data, q, v, tau + passive)
        assert np.abs(robot.forward_dynamics(q, v, tau) - acc).max() < TOL * scale(acc)
        assert np.abs(robot.integrate(q, v) - pin.integrate(model, q, v)).max() < TOL
        assert np.abs(robot.difference(q, q1) - pin.difference(model, q, q1)).max() < TOL


def scene_paths() -> list[Path]:
    return sorted((ROOT / "models").glob("*/scene.xml"))


def test_models_directory_has_the_arm3_scene():
    assert ROOT / "models" / "arm3" / "scene.xml" in scene_paths()


@pytest.mark.parametrize("path", scene_paths(), ids=lambda p: p.parent.name)
def test_every_scene_in_models_matches_pinocchio_on_random_configurations(path):
    parts = unsupported_parts(mujoco.MjModel.from_xml_path(str(path)))
    if parts:  # refused by name, then loaded when those parts are explicitly ignored
        with pytest.raises(ModelError, match=list(parts)[0]):
            Robot.from_mjcf(path)
        if "flex" in parts:
            return
        with pytest.warns(UserWarning, match="ignores"):
            robot = Robot.from_mjcf(path, ignore=tuple(parts))
    else:
        robot = Robot.from_mjcf(path)
    if path.parent.name in SCENES_WITHOUT_JOINTS:
        assert robot.nq == 0 and robot.mj_model.nq == 0
        return
    assert robot.nq > 0, f"{path} has no joints: list it in SCENES_WITHOUT_JOINTS"
    assert_matches_pinocchio(robot)


def every_joint_type_model() -> pin.Model:
    """A random tree with every joint type the toolkit supports, damping and armature."""
    pin.seed(3)
    rng = np.random.default_rng(3)
    comp = pin.JointModelComposite()
    comp.addJoint(pin.JointModelRY(), pin.SE3.Random())
    comp.addJoint(pin.JointModelPZ(), pin.SE3.Random())
    comp.addJoint(pin.JointModelSpherical(), pin.SE3.Random())
    joints = [
        pin.JointModelFreeFlyer(),
        pin.JointModelRX(),
        pin.JointModelRevoluteUnaligned(np.array([0.0, 0.6, 0.8])),
        pin.JointModelPY(),
        pin.JointModelPrismaticUnaligned(np.array([0.6, 0.0, 0.8])),
        pin.JointModelRUBZ(),
        pin.JointModelSpherical(),
        pin.JointModelPlanar(),
        pin.JointModelTranslation(),
        pin.JointModelHY(0.2),
        pin.JointModelHelicalUnaligned(np.array([0.0, 0.6, 0.8]), -0.3),
        pin.JointModelSphericalZYX(),
        pin.JointModelUniversal(np.array([1.0, 0, 0]), np.array([0, 0.0, 1])),
        pin.JointModelRevoluteUnboundedUnaligned(),
        comp,
    ]
    model, parent = pin.Model(), 0
    for k, joint in enumerate(joints):
        # branch every third joint off the grandparent so the tree is not a chain
        jid = model.addJoint(
            parent if k % 3 else max(0, parent - 1), joint, pin.SE3.Random(), f"j{k}"
        )
        model.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
        model.addFrame(pin.Frame(f"b{k}", jid, pin.SE3.Random(), pin.FrameType.OP_FRAME))
        parent = jid
    model.armature[:] = rng.uniform(0, 0.5, model.nv)
    model.damping[:] = rng.uniform(0, 0.5, model.nv)
    return model


@pytest.fixture(scope="module")
def every_joint_robot() -> Robot:
    return Robot(every_joint_type_model())


def test_every_supported_joint_type_matches_pinocchio(every_joint_robot):
    kinds = {j.shortname() for j in every_joint_robot.model.joints[1:]}
    assert len(kinds) == 15
    assert_matches_pinocchio(every_joint_robot, frames=["b0", "b5", "b9", "b14"])


def test_numpy_in_gives_numpy_out_and_symbols_give_expressions(every_joint_robot):
    robot = every_joint_robot
    q = pin.neutral(robot.model)
    assert isinstance(robot.mass_matrix(q), np.ndarray)
    assert robot.rnea(q, np.zeros(robot.nv), np.zeros(robot.nv)).shape == (robot.nv,)
    qs = ca.SX.sym("q", robot.nq)
    assert isinstance(robot.mass_matrix(qs), ca.SX)
    qm = ca.MX.sym("q", robot.nq)
    M = ca.Function("M", [qm], [robot.mass_matrix(qm)])(q)
    assert np.abs(np.array(M) - robot.mass_matrix(q)).max() < 1e-14


def fd_jacobian(f, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = []
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = h
        cols.append((np.asarray(f(x + e)).ravel() - np.asarray(f(x - e)).ravel()) / (2 * h))
    return np.array(cols).T


def test_casadi_derivatives_agree_with_finite_differences_in_the_tangent_space(every_joint_robot):
    robot = every_joint_robot
    sampler = sampling_model(robot.model)
    pin.seed(1)
    rng = np.random.default_rng(1)
    q0 = pin.randomConfiguration(sampler)
    v, tau = rng.normal(size=(2, robot.nv))
    dq = ca.SX.sym("dq", robot.nv)
    qs = robot.integrate(q0, dq)  # q0 (+) dq: derivatives through the Lie-group map too
    outs = {
        "rnea": robot.rnea(qs, v, tau),
        "forward_dynamics": robot.forward_dynamics(qs, v, tau),
        "frame_position": robot.frame_position("b14", qs),
        "mass_matrix": ca.vec(robot.mass_matrix(qs)),
        "difference": robot.difference(q0, qs),
    }
    for name, expr in outs.items():
        f = ca.Function(name, [dq], [expr])
        J = ca.Function("J", [dq], [ca.jacobian(expr, dq)])
        x0 = np.zeros(robot.nv)
        ref = fd_jacobian(lambda x, f=f: f(x), x0)
        err = np.abs(np.array(J(x0)) - ref).max()
        assert err < 1e-6 * scale(ref), f"{name}: {err}"
    vs = ca.SX.sym("v", robot.nv)
    q_num = robot.integrate(q0, 0.1 * rng.normal(size=robot.nv))
    expr = robot.forward_dynamics(q_num, vs, tau)
    J = ca.Function("J", [vs], [ca.jacobian(expr, vs)])(v)
    ref = fd_jacobian(lambda x: robot.forward_dynamics(q_num, x, tau), v)
    assert np.abs(np.array(J) - ref).max() < 1e-6 * scale(ref)


def test_hessian_of_rnea_is_finite_and_right_at_the_identity_quaternion(every_joint_robot):
    robot = every_joint_robot
    dq = ca.SX.sym("dq", robot.nv)
    q0 = pin.neutral(robot.model)
    e = ca.sumsqr(robot.rnea(robot.integrate(q0, dq), np.ones(robot.nv), np.ones(robot.nv)))
    H = np.array(ca.Function("H", [dq], [ca.hessian(e, dq)[0]])(np.zeros(robot.nv)))
    assert np.isfinite(H).all()
    grad = ca.Function("g", [dq], [ca.gradient(e, dq)])
    eps = 1e-6
    H_fd = np.column_stack(
        [
            (np.array(grad(eps * ei)) - np.array(grad(-eps * ei))).ravel() / (2 * eps)
            for ei in np.eye(robot.nv)
        ]
    )
    assert np.abs(H - H_fd).max() < 1e-5 * scale(H)


def test_unsupported_joint_type_raises_model_error_naming_it():
    model = pin.Model()
    model.addJoint(0, pin.JointModelEllipsoid(), pin.SE3.Identity(), "wobbly")
    with pytest.raises(ModelError, match="wobbly.*JointModelEllipsoid"):
        Robot(model)


COMPOSITE_BALL_FREE = """
<mujoco><compiler angle="radian"/><worldbody>
  <body name="base" pos="0.1 0.2 0.3" quat="0.9 0.1 0.3 0.2"><freejoint name="root"/>
    <geom type="box" size="0.1 0.2 0.05" mass="2"/>
    <body name="multi" pos="0.2 0 0">
      <joint name="m_hinge" type="hinge" axis="0 0.6 0.8" pos="0.05 0 0" range="-1 1"/>
      <joint name="m_slide" type="slide" axis="1 1 0" range="-0.1 0.2" damping="0.4"/>
      <joint name="m_x" type="hinge" axis="1 0 0" range="-2 2" armature="0.02"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="0.7"/>
      <body name="ball" pos="0.3 0 0"><joint name="b" type="ball" damping="0.1"/>
        <geom type="ellipsoid" size="0.05 0.08 0.1" pos="0 0 0.1" mass="0.4"/>
        <site name="tip" pos="0 0 0.2"/></body>
    </body>
  </body>
</worldbody></mujoco>"""


def test_mjcf_composite_ball_and_free_joints_match_pinocchio():
    robot = Robot.from_mjcf(COMPOSITE_BALL_FREE)
    kinds = [j.shortname() for j in robot.model.joints][1:]
    assert kinds == ["JointModelFreeFlyer", "JointModelComposite", "JointModelSpherical"]
    assert robot.model.damping.max() > 0 and robot.model.armature.max() > 0
    assert_matches_pinocchio(robot, frames=["tip", "multi"])


def panda_urdf() -> tuple[Path, Path]:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install -e '.[dev]')")
    share = Path(dist.locate_file("cmeel.prefix/share"))
    return share / "example-robot-data/robots/panda_description/urdf/panda.urdf", share


@pytest.fixture(scope="module")
def panda() -> Robot:
    urdf, share = panda_urdf()
    fingers = ["panda_finger_joint1", "panda_finger_joint2"]
    return Robot.from_urdf(urdf, package_dirs=[share], lock_joints=fingers)


def test_panda_urdf_with_meshes_loads_as_a_7_dof_arm(panda):
    assert (panda.nq, panda.nv) == (7, 7)
    assert len(panda.collision_model.geometryObjects) > 7


def test_panda_matches_pinocchio_on_random_configurations(panda):
    assert_matches_pinocchio(panda, frames=["panda_hand_tcp", "panda_link4"])


def test_planar_continuous_and_unaligned_urdf_joints_match_pinocchio(tmp_path):
    inertial = (
        '<inertial><mass value="{m}"/><origin xyz="0.1 0.05 0.02"/>'
        '<inertia ixx="0.01" iyy="0.02" izz="0.025" ixy="0.001" ixz="0" iyz="0.002"/></inertial>'
    )
    links = "".join(f'<link name="l{i}">{inertial.format(m=1 + i)}</link>' for i in range(1, 5))
    urdf = f"""<robot name="u"><link name="base"/>{links}
      <joint name="pl" type="planar"><parent link="base"/><child link="l1"/></joint>
      <joint name="c" type="continuous"><parent link="l1"/><child link="l2"/>
        <origin xyz="0.2 0 0" rpy="0.1 0.2 0.3"/><axis xyz="1 0 0"/></joint>
      <joint name="p" type="prismatic"><parent link="l2"/><child link="l3"/>
        <origin xyz="0 0.2 0"/><axis xyz="0.6 0 0.8"/>
        <limit lower="-0.1" upper="0.2" effort="1" velocity="1"/></joint>
      <joint name="r" type="revolute"><parent link="l3"/><child link="l4"/>
        <origin xyz="0 0.2 0"/><axis xyz="0 0.6 0.8"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/><dynamics damping="0.3"/></joint>
    </robot>"""
    path = tmp_path / "u.urdf"
    path.write_text(urdf)
    robot = Robot.from_urdf(path)
    kinds = [j.shortname() for j in robot.model.joints][1:]
    assert kinds == [
        "JointModelPlanar",
        "JointModelRUBX",
        "JointModelPrismaticUnaligned",
        "JointModelRevoluteUnaligned",
    ]
    assert robot.model.damping[-1] == 0.3
    assert_matches_pinocchio(robot, frames=["l4", "l2"])
    floating = Robot.from_urdf(path, floating_base=True)
    assert floating.model.joints[1].shortname() == "JointModelFreeFlyer"
    assert floating.nq == robot.nq + 7
