"""Joint maps in casadi against Pinocchio: placements, exp/log, integrate, difference."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from toolkit.errors import ModelError
from toolkit.robot.joints import (
    flatten_joint,
    joint_difference,
    joint_integrate,
    joint_transform,
    quat_exp,
    quat_log,
    quat_to_rot,
)

JOINTS = {
    "revolute_x": pin.JointModelRX(),
    "revolute_unaligned": pin.JointModelRevoluteUnaligned(
        np.array([0.3, -0.5, 0.8]) / np.sqrt(0.98)
    ),
    "prismatic_unaligned": pin.JointModelPrismaticUnaligned(np.array([0.0, 0.6, 0.8])),
    "helical_z": pin.JointModelHZ(0.05),
    "continuous_y": pin.JointModelRUBY(),
    "spherical": pin.JointModelSpherical(),
    "free": pin.JointModelFreeFlyer(),
    "planar": pin.JointModelPlanar(),
    "translation": pin.JointModelTranslation(),
    "spherical_zyx": pin.JointModelSphericalZYX(),
}


def one_joint_model(jmodel) -> pin.Model:
    model = pin.Model()
    model.addJoint(0, jmodel, pin.SE3.Identity(), "j")
    return model


def chain_placement(jmodel, q: np.ndarray) -> np.ndarray:
    """4x4 placement of the joint frame from the toolkit's chain of elementary joints."""
    T = np.eye(4)
    for placement, spec in flatten_joint(jmodel):
        R, p = joint_transform(spec, ca.DM(q[spec.iq : spec.iq + spec.nq]))
        step = np.eye(4)
        step[:3, :3], step[:3, 3] = np.array(ca.DM(R)), np.array(ca.DM(p)).ravel()
        T = T @ placement.homogeneous @ step
    return T


def evaluate(fun, spec, *args):
    return np.array(ca.DM(fun(spec, *[ca.DM(a) for a in args]))).ravel()


@pytest.mark.parametrize("name", sorted(JOINTS))
def test_joint_placements_match_pinocchio_on_random_configurations(name):
    model = one_joint_model(JOINTS[name])
    data = model.createData()
    jmodel = model.joints[1]
    pin.seed(1)
    for _ in range(5):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        pin.forwardKinematics(model, data, q)
        np.testing.assert_allclose(chain_placement(jmodel, q), data.oMi[1].homogeneous, atol=1e-12)


@pytest.mark.parametrize("name", ["revolute_x", "continuous_y", "spherical", "free", "planar"])
def test_integrate_and_difference_match_pinocchio_and_invert_each_other(name):
    model = one_joint_model(JOINTS[name])
    (placement, spec), *rest = flatten_joint(model.joints[1])
    assert not rest
    rng = np.random.default_rng(2)
    pin.seed(2)
    for _ in range(5):
        q0 = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v = rng.normal(size=model.nv)
        q1 = evaluate(joint_integrate, spec, q0, v)
        np.testing.assert_allclose(q1, pin.integrate(model, q0, v), atol=1e-12)
        d = evaluate(joint_difference, spec, q0, q1)
        np.testing.assert_allclose(d, pin.difference(model, q0, q1), atol=1e-10)


@pytest.mark.parametrize("angle", [0.0, 1e-7, 1e-4, 0.3, 2.0, np.pi - 1e-6])
def test_quaternion_exp_and_log_match_pinocchio_near_zero_and_near_pi(angle):
    axis = np.array([0.2, -0.6, 0.77])
    w = angle * axis / np.linalg.norm(axis)
    qs = np.array(ca.DM(quat_exp(ca.DM(w)))).ravel()
    R = np.array(ca.DM(quat_to_rot(*[ca.DM(c) for c in qs])))
    np.testing.assert_allclose(R, pin.exp3(w), atol=1e-14)
    np.testing.assert_allclose(np.array(ca.DM(quat_log(ca.DM(qs)))).ravel(), w, atol=1e-12)
    np.testing.assert_allclose(pin.log3(R), w, atol=1e-6)  # Pinocchio's own, for reference


def test_the_exp_map_has_finite_exact_derivatives_at_zero():
    w = ca.SX.sym("w", 3)
    J = ca.Function("J", [w], [ca.jacobian(quat_exp(w), w)])
    eps = 1e-6
    fd = np.column_stack(
        [
            (
                np.array(ca.DM(quat_exp(ca.DM(eps * e))))
                - np.array(ca.DM(quat_exp(ca.DM(-eps * e))))
            ).ravel()
            / (2 * eps)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(np.array(J(np.zeros(3))), fd, atol=1e-9)
    np.testing.assert_allclose(np.array(J(np.zeros(3)))[:3], 0.5 * np.eye(3), atol=1e-15)


def test_a_composite_joint_flattens_into_its_sub_joints_with_their_placements():
    comp = pin.JointModelComposite()
    comp.addJoint(pin.JointModelRZ(), pin.SE3.Identity())
    comp.addJoint(pin.JointModelPX(), pin.SE3(pin.utils.rotate("y", 0.4), np.array([0.1, 0, 0.2])))
    model = one_joint_model(comp)
    chain = flatten_joint(model.joints[1])
    assert [spec.kind for _, spec in chain] == ["screw", "screw"]
    assert [spec.iq for _, spec in chain] == [0, 1]
    data = model.createData()
    for q in (np.array([0.3, -0.2]), np.array([-1.2, 0.5])):
        pin.forwardKinematics(model, data, q)
        np.testing.assert_allclose(
            chain_placement(model.joints[1], q), data.oMi[1].homogeneous, atol=1e-12
        )


def test_an_unsupported_joint_type_is_refused_with_its_name():
    class Fake:
        idx_q = idx_v = 0

        def shortname(self):
            return "JointModelMimic"

    with pytest.raises(ModelError, match="joint 'm' has unsupported type JointModelMimic"):
        flatten_joint(Fake(), "m")
