"""Joint models of a pin.Model as casadi expressions: placement, motion subspace, Lie-group maps."""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin

from toolkit.errors import ModelError

#: Pinocchio joint types that reduce to a screw motion about a constant axis (nq = nv = 1).
SCREW_TYPES = (
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
    "JointModelHX",
    "JointModelHY",
    "JointModelHZ",
    "JointModelHelicalUnaligned",
)
#: Continuous revolute joints, configuration (cos, sin) (nq = 2, nv = 1).
UNBOUNDED_TYPES = (
    "JointModelRUBX",
    "JointModelRUBY",
    "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
)
#: Every joint type the toolkit turns into casadi expressions.
SUPPORTED_TYPES = (
    SCREW_TYPES
    + UNBOUNDED_TYPES
    + (
        "JointModelSpherical",
        "JointModelFreeFlyer",
        "JointModelPlanar",
        "JointModelTranslation",
        "JointModelSphericalZYX",
        "JointModelUniversal",
        "JointModelComposite",
    )
)

_EPS = 1e-6  # below this squared angle [rad^2] Taylor series replace the closed forms


@dataclass
class JointSpec:
    """One elementary joint (composite joints are split into a chain of these).

    Attributes:
        kind: "screw", "unbounded", "spherical", "free", "planar" or "translation".
        S: motion subspace (6 x nv, linear rows first) in the joint's child frame; constant
            for every kind here, so the joint bias acceleration is zero.
        iq: index of the first configuration coordinate in q.
        iv: index of the first velocity coordinate in v.
        nq: configuration size.
        nv: velocity size.
    """

    kind: str
    S: np.ndarray
    iq: int
    iv: int
    nq: int = field(init=False)
    nv: int = field(init=False)

    def __post_init__(self) -> None:
        sizes = {"screw": (1, 1), "unbounded": (2, 1), "spherical": (4, 3), "free": (7, 6)}
        sizes.update({"planar": (4, 3), "translation": (3, 3)})
        self.nq, self.nv = sizes[self.kind]


def _screw_spec(S: np.ndarray, kind: str, iq: int, iv: int) -> JointSpec:
    S = np.where(np.abs(S) < 1e-14, 0.0, np.asarray(S, dtype=float)).reshape(6, 1)
    return JointSpec(kind, S, iq, iv)


def _elementary(kind: str, iq: int, iv: int) -> JointSpec:
    eye = np.eye(6)
    S = {
        "spherical": eye[:, 3:],
        "free": eye,
        "planar": eye[:, [0, 1, 5]],
        "translation": eye[:, :3],
    }[kind]
    return JointSpec(kind, S.copy(), iq, iv)


def _motion_axis(jmodel: pin.JointModel) -> np.ndarray:
    """Constant motion subspace of a 1-DoF joint, read from Pinocchio's own joint data."""
    data = jmodel.createData()
    q = np.zeros(jmodel.nq)
    if jmodel.nq == 2:  # (cos, sin) of a zero angle
        q[0] = 1.0
    jmodel.calc(data, q)
    return np.asarray(data.S, dtype=float).reshape(6)


def flatten_joint(jmodel: pin.JointModel, name: str = "?") -> list[tuple[pin.SE3, JointSpec]]:
    """Split a Pinocchio joint into a chain of elementary joints with fixed placements.

    Args:
        jmodel: the joint (model.joints[i]); its idx_q/idx_v locate it in q and v.
        name: the joint's name, for error messages.

    Returns:
        (placement, spec) pairs, one per elementary joint, in chain order; placement is the fixed
        transform from the previous elementary joint's frame (identity for the first one, whose
        placement is model.jointPlacements[i]) to this joint's frame.

    Raises:
        ModelError: the joint type (or a sub-joint of a composite) is not supported.
    """
    kind = jmodel.shortname()
    iq, iv = jmodel.idx_q, jmodel.idx_v
    one = pin.SE3.Identity()
    if kind in SCREW_TYPES:
        return [(one, _screw_spec(_motion_axis(jmodel), "screw", iq, iv))]
    if kind in UNBOUNDED_TYPES:
        return [(one, _screw_spec(_motion_axis(jmodel), "unbounded", iq, iv))]
    simple = {
        "JointModelSpherical": "spherical",
        "JointModelFreeFlyer": "free",
        "JointModelPlanar": "planar",
        "JointModelTranslation": "translation",
    }
    if kind in simple:
        return [(one, _elementary(simple[kind], iq, iv))]
    if kind == "JointModelSphericalZYX":  # R = Rz(q0) Ry(q1) Rx(q2), v = Euler-angle rates
        axes = np.eye(3)[[2, 1, 0]]
        return [
            (one, _screw_spec(np.r_[np.zeros(3), a], "screw", iq + k, iv + k))
            for k, a in enumerate(axes)
        ]
    if kind == "JointModelUniversal":  # R = R(axis1, q0) R(axis2, q1)
        j = jmodel.extract()
        axes = [np.asarray(j.axis1, float), np.asarray(j.axis2, float)]
        return [
            (one, _screw_spec(np.r_[np.zeros(3), a], "screw", iq + k, iv + k))
            for k, a in enumerate(axes)
        ]
    if kind == "JointModelComposite":
        comp = jmodel.extract()
        chain: list[tuple[pin.SE3, JointSpec]] = []
        for sub, placement in zip(comp.joints, comp.jointPlacements, strict=True):
            parts = flatten_joint(sub, name)
            chain.append((pin.SE3(placement) * parts[0][0], parts[0][1]))
            chain.extend(parts[1:])
        return chain
    raise ModelError(
        f"joint '{name}' has unsupported type {kind}; supported: {', '.join(SUPPORTED_TYPES)}"
    )


# ----------------------------------------------------------------------------- small maths


def skew(v: ca.SX) -> ca.SX:
    """Skew-symmetric matrix [v]x with [v]x w = v x w."""
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0)
    )


def _safe(theta2: ca.SX) -> ca.SX:
    """|theta| computed without a NaN derivative at zero (the branch is unused there)."""
    return ca.sqrt(ca.if_else(theta2 < _EPS, 1.0, theta2))


def axis_rotation(axis: np.ndarray, c: ca.SX, s: ca.SX) -> ca.SX:
    """Rotation about a unit axis from (cos, sin) of the angle (Rodrigues)."""
    K = skew(ca.DM(axis))
    return ca.DM.eye(3) + s * K + (1 - c) * ca.mtimes(K, K)


def quat_to_rot(x: ca.SX, y: ca.SX, z: ca.SX, w: ca.SX) -> ca.SX:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        ca.horzcat(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        ca.horzcat(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


def quat_mul(a: ca.SX, b: ca.SX) -> ca.SX:
    """Hamilton product of quaternions stored (x, y, z, w)."""
    av, aw, bv, bw = a[:3], a[3], b[:3], b[3]
    return ca.vertcat(aw * bv + bw * av + ca.cross(av, bv), aw * bw - ca.dot(av, bv))


def quat_exp(w: ca.SX) -> ca.SX:
    """Unit quaternion (x, y, z, w) of the rotation vector w [rad]."""
    t2 = ca.dot(w, w)
    t = _safe(t2)
    half_sinc = ca.if_else(t2 < _EPS, 0.5 - t2 / 48 + t2**2 / 3840, ca.sin(t / 2) / t)
    cos_half = ca.if_else(t2 < _EPS, 1 - t2 / 8 + t2**2 / 384, ca.cos(t / 2))
    return ca.vertcat(half_sinc * w, cos_half)


def quat_log(q: ca.SX) -> ca.SX:
    """Rotation vector [rad] of a unit quaternion (x, y, z, w), angle in [0, pi]."""
    q = ca.if_else(q[3] < 0, -q, q)
    v, w = q[:3], q[3]
    n2 = ca.dot(v, v)
    n = _safe(n2)
    factor = ca.if_else(n2 < _EPS, 2 / w * (1 - n2 / (3 * w * w)), 2 * ca.atan2(n, w) / n)
    return factor * v


def _se3_V(w: ca.SX) -> ca.SX:
    """Left Jacobian V(w) of SO(3): exp6((v, w)) translates by V(w) v."""
    t2 = ca.dot(w, w)
    t = _safe(t2)
    b = ca.if_else(t2 < _EPS, 0.5 - t2 / 24 + t2**2 / 720, (1 - ca.cos(t)) / t2)
    c = ca.if_else(t2 < _EPS, 1 / 6 - t2 / 120 + t2**2 / 5040, (t - ca.sin(t)) / (t2 * t))
    K = skew(w)
    return ca.DM.eye(3) + b * K + c * ca.mtimes(K, K)


def _se3_Vinv(w: ca.SX) -> ca.SX:
    """Inverse of _se3_V(w)."""
    t2 = ca.dot(w, w)
    t = _safe(t2)
    d = ca.if_else(
        t2 < _EPS,
        1 / 12 + t2 / 720 + t2**2 / 30240,
        (1 - t * ca.sin(t) / (2 * (1 - ca.cos(t)))) / t2,
    )
    K = skew(w)
    return ca.DM.eye(3) - 0.5 * K + d * ca.mtimes(K, K)


def _se2_ab(t: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(sin t / t, (1 - cos t) / t) with their Taylor series near zero."""
    t2 = t * t
    small = t2 < _EPS
    ts = ca.if_else(small, 1.0, t)
    a = ca.if_else(small, 1 - t2 / 6 + t2**2 / 120, ca.sin(ts) / ts)
    b = ca.if_else(small, t / 2 - t * t2 / 24 + t * t2**2 / 720, (1 - ca.cos(ts)) / ts)
    return a, b


def _same_hemisphere(q: ca.SX, ref: ca.SX) -> ca.SX:
    """The sign Pinocchio's SE(3) integration returns: the quaternion closest to ref."""
    return ca.if_else(ca.dot(q, ref) < 0, -q, q)


def _rot2(c: ca.SX, s: ca.SX) -> ca.SX:
    return ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))


# ----------------------------------------------------------------------------- joint maps


def joint_transform(spec: JointSpec, qj: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Placement (R, p) of the joint's child frame in its parent frame, as a function of q_j."""
    if spec.kind in ("screw", "unbounded"):
        lin, ang = spec.S[:3, 0], spec.S[3:, 0]
        if not ang.any():
            return ca.SX.eye(3), ca.DM(lin) * qj[0]
        if spec.kind == "screw":
            c, s, angle = ca.cos(qj[0]), ca.sin(qj[0]), qj[0]
        else:
            c, s, angle = qj[0], qj[1], ca.atan2(qj[1], qj[0])
        n = float(np.linalg.norm(ang))
        R = axis_rotation(ang / n, c, s)
        pitch = float(ang @ lin) / n**2
        if np.linalg.norm(lin - pitch * ang) > 1e-12:  # pragma: no cover - not a Pinocchio joint
            raise ModelError(f"joint motion {spec.S.ravel()} is not a screw through the origin")
        p = ca.DM(ang * pitch) * angle if pitch != 0.0 else ca.DM.zeros(3)
        return R, p
    if spec.kind == "spherical":
        return quat_to_rot(qj[0], qj[1], qj[2], qj[3]), ca.DM.zeros(3)
    if spec.kind == "free":
        return quat_to_rot(qj[3], qj[4], qj[5], qj[6]), qj[:3]
    if spec.kind == "planar":
        c, s = qj[2], qj[3]
        R = ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))
        return R, ca.vertcat(qj[0], qj[1], 0)
    if spec.kind == "translation":
        return ca.SX.eye(3), qj[:3]
    raise ModelError(f"unknown joint kind {spec.kind}")  # pragma: no cover


def joint_integrate(spec: JointSpec, qj: ca.SX, vj: ca.SX) -> ca.SX:
    """q_j (+) v_j: configuration reached after moving with velocity v_j for one second."""
    if spec.kind in ("screw", "translation"):
        return qj + vj
    if spec.kind == "unbounded":
        c, s = ca.cos(vj[0]), ca.sin(vj[0])
        return ca.vertcat(qj[0] * c - qj[1] * s, qj[1] * c + qj[0] * s)
    if spec.kind == "spherical":
        return quat_mul(qj, quat_exp(vj))  # Pinocchio keeps the raw product's sign here
    if spec.kind == "free":
        R = quat_to_rot(qj[3], qj[4], qj[5], qj[6])
        p = qj[:3] + ca.mtimes(R, ca.mtimes(_se3_V(vj[3:]), vj[:3]))
        return ca.vertcat(p, _same_hemisphere(quat_mul(qj[3:], quat_exp(vj[3:])), qj[3:]))
    if spec.kind == "planar":
        c, s, t = qj[2], qj[3], vj[2]
        a, b = _se2_ab(t)
        step = ca.mtimes(_rot2(a, b), vj[:2])
        p = qj[:2] + ca.mtimes(_rot2(c, s), step)
        ct, st = ca.cos(t), ca.sin(t)
        return ca.vertcat(p, c * ct - s * st, s * ct + c * st)
    raise ModelError(f"unknown joint kind {spec.kind}")  # pragma: no cover


def joint_difference(spec: JointSpec, q0: ca.SX, q1: ca.SX) -> ca.SX:
    """q1 (-) q0: the velocity v_j with q0 (+) v_j = q1 (shortest way on rotations)."""
    if spec.kind in ("screw", "translation"):
        return q1 - q0
    if spec.kind == "unbounded":
        return ca.atan2(q0[0] * q1[1] - q0[1] * q1[0], q0[0] * q1[0] + q0[1] * q1[1])
    if spec.kind == "spherical":
        conj = ca.vertcat(-q0[:3], q0[3])
        return quat_log(quat_mul(conj, q1))
    if spec.kind == "free":
        conj = ca.vertcat(-q0[3:6], q0[6])
        w = quat_log(quat_mul(conj, q1[3:]))
        R0 = quat_to_rot(q0[3], q0[4], q0[5], q0[6])
        rel = ca.mtimes(R0.T, q1[:3] - q0[:3])
        return ca.vertcat(ca.mtimes(_se3_Vinv(w), rel), w)
    if spec.kind == "planar":
        c0, s0, c1, s1 = q0[2], q0[3], q1[2], q1[3]
        t = ca.atan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1)
        rel = ca.mtimes(_rot2(c0, s0).T, q1[:2] - q0[:2])
        a, b = _se2_ab(t)
        vxy = ca.mtimes(ca.vertcat(ca.horzcat(a, b), ca.horzcat(-b, a)), rel) / (a * a + b * b)
        return ca.vertcat(vxy, t)
    raise ModelError(f"unknown joint kind {spec.kind}")  # pragma: no cover
