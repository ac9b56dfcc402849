"""MuJoCo equality constraints as holonomic constraints ``c(q) = 0`` with Jacobians ``dc/dv``.

The residuals and Jacobians are MuJoCo's own (``mj_instantiateEquality``): the equality rows
of ``efc_pos`` and ``efc_J``.

- ``joint``: ``c = q1 - q1_0 - P(q2 - q2_0)`` with the quartic ``P`` of ``polycoef`` (q_0 is
  qpos0); one joint alone: ``c = q1 - q1_0 - polycoef[0]``.
- ``tendon``: the same with fixed-tendon lengths and their ``length0``.
- ``connect``: ``c = p1 - p2`` (3 rows), anchor points on both bodies (or two sites).
- ``weld``: ``c = (p1 - p2, torquescale * vec(e))`` (6 rows), ``e`` the quaternion of
  ``R2^T R1 R_rel``; its rotational Jacobian is ``0.5 (w I - [vec(e)]x) R2^T (w1 - w2)``.
  ``e`` is taken with ``w >= 0`` (MuJoCo's sign follows its body quaternions: the rows agree
  up to that sign).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np
import pinocchio as pin

from toolkit.robot.joints import skew
from toolkit.robot.rbd import RigidBodyTree
from toolkit.robot.tendons import FixedTendon

_E = mujoco.mjtEq
KINDS = {int(_E.mjEQ_CONNECT): "connect", int(_E.mjEQ_WELD): "weld"}
KINDS.update({int(_E.mjEQ_JOINT): "joint", int(_E.mjEQ_TENDON): "tendon"})
ROWS = {"connect": 3, "weld": 6, "joint": 1, "tendon": 1}


@dataclass(frozen=True)
class Side:
    """One side of a connect or weld: a Pinocchio frame and a fixed offset in it."""

    frame: int
    offset: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class Equality:
    """One equality constraint of the MJCF.

    Attributes:
        name: its name (``equality<k>`` when unnamed).
        index: MuJoCo equality id.
        kind: "joint", "tendon", "connect" or "weld".
        objects: names of the one or two joints, tendons, bodies or sites.
        active: active at the start (MuJoCo's ``eq_active0``).
        rows: number of constraint rows (1, 3 or 6).
        polycoef: (c0..c4) of a joint or tendon equality.
        torquescale: weight of a weld's rotational rows.
    """

    name: str
    index: int
    kind: str
    objects: tuple[str, ...]
    active: bool
    rows: int
    polycoef: tuple[float, ...] = ()
    torquescale: float = 1.0
    scalars: tuple = ()  # joint: (iq, iv, ref) per object; tendon: (FixedTendon,) per object
    sides: tuple = ()  # connect/weld: two Side


def _frame(model: pin.Model, name: str, kind: pin.FrameType) -> int:
    for i, f in enumerate(model.frames):
        if f.name == name and f.type == kind:
            return i
    raise KeyError(name)


def _sides(m: mujoco.MjModel, e: int, model: pin.Model, kind: str) -> tuple[Side, Side]:
    data, ids = m.eq_data[e], (int(m.eq_obj1id[e]), int(m.eq_obj2id[e]))
    if int(m.eq_objtype[e]) == int(mujoco.mjtObj.mjOBJ_SITE):
        names = [m.site(s).name or f"site{s}" for s in ids]  # as from_mujoco names them
        frames = [_frame(model, n, pin.FrameType.OP_FRAME) for n in names]
        return tuple(Side(f, np.zeros(3), np.eye(3)) for f in frames)
    frames = [0 if b == 0 else _frame(model, m.body(b).name, pin.FrameType.BODY) for b in ids]
    if kind == "connect":
        anchors = (data[0:3], data[3:6])
        rel = np.eye(3)
    else:  # a weld's first anchor belongs to the second body
        anchors = (data[3:6], data[0:3])
        rel = np.zeros(9)
        mujoco.mju_quat2Mat(rel, data[6:10] / np.linalg.norm(data[6:10]))
        rel = rel.reshape(3, 3)
    return (
        Side(frames[0], np.array(anchors[0], float), rel),
        Side(frames[1], np.array(anchors[1], float), np.eye(3)),
    )


def read_equalities(
    m: mujoco.MjModel, model: pin.Model, tendons: list[FixedTendon]
) -> list[Equality]:
    """The joint, tendon, connect and weld equalities of a compiled model (others left out)."""
    by_id = {t.index: t for t in tendons}
    out = []
    for e in range(m.neq):
        kind = KINDS.get(int(m.eq_type[e]))
        if kind is None:
            continue
        ids = [int(m.eq_obj1id[e]), int(m.eq_obj2id[e])]
        obj = {"joint": mujoco.mjtObj.mjOBJ_JOINT, "tendon": mujoco.mjtObj.mjOBJ_TENDON}.get(
            kind, m.eq_objtype[e]
        )
        names = tuple(mujoco.mj_id2name(m, obj, i) or f"#{i}" for i in ids if i >= 0)
        common = dict(
            name=m.eq(e).name or f"equality{e}", index=e, kind=kind, objects=names,
            active=bool(m.eq_active0[e]), rows=ROWS[kind],
        )  # fmt: skip
        if kind == "joint":
            sc = tuple(
                (int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j]), float(m.qpos0[m.jnt_qposadr[j]]))
                for j in ids
                if j >= 0
            )
            out.append(Equality(**common, polycoef=tuple(m.eq_data[e, :5]), scalars=sc))
        elif kind == "tendon":
            sc = tuple(by_id[t] for t in ids if t >= 0)
            out.append(Equality(**common, polycoef=tuple(m.eq_data[e, :5]), scalars=sc))
        else:
            ts = float(m.eq_data[e, 10]) if kind == "weld" else 1.0
            out.append(Equality(**common, torquescale=ts, sides=_sides(m, e, model, kind)))
    return out


def _poly(c: tuple[float, ...], x):
    return c[1] * x + c[2] * x**2 + c[3] * x**3 + c[4] * x**4, (
        c[1] + 2 * c[2] * x + 3 * c[3] * x**2 + 4 * c[4] * x**3
    )


def _scalar(eq: Equality, q: ca.SX, nv: int) -> tuple[ca.SX, ca.SX]:
    """(value minus reference, Jacobian row) of each scalar object of a joint/tendon equality."""
    out = []
    for s in eq.scalars:
        if eq.kind == "joint":
            iq, iv, ref = s
            row = ca.DM.zeros(1, nv)
            row[iv] = 1.0
            out.append((q[iq] - ref, row))
        else:
            out.append((s.length(q) - s.length0, ca.DM(s.moment).T))
    return out


def _side(tree: RigidBodyTree, side: Side, q: ca.SX):
    R, p = tree.frame_placement(side.frame, q)
    pos = p + ca.mtimes(R, ca.DM(side.offset))
    J = tree.frame_jacobian(side.frame, q)
    Jp = J[:3, :] - ca.mtimes(skew(pos - p), J[3:, :])
    return pos, ca.mtimes(R, ca.DM(side.rotation)), Jp, J[3:, :]


def residual_and_jacobian(eq: Equality, tree: RigidBodyTree, q: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Residual c(q) (rows) and Jacobian dc/dv (rows x nv) of one equality, as SX."""
    nv = tree.nv
    if eq.kind in ("joint", "tendon"):
        parts = _scalar(eq, q, nv)
        (x1, J1), c = parts[0], eq.polycoef
        if len(parts) == 1:
            return x1 - c[0], J1
        x2, J2 = parts[1]
        value, slope = _poly(c, x2)
        return x1 - c[0] - value, J1 - slope * J2
    p1, R1, Jp1, Jw1 = _side(tree, eq.sides[0], q)
    p2, R2, Jp2, Jw2 = _side(tree, eq.sides[1], q)
    r, J = p1 - p2, Jp1 - Jp2
    if eq.kind == "connect":
        return r, J
    Re = ca.mtimes(R2.T, R1)
    w = 0.5 * ca.sqrt(1.0 + Re[0, 0] + Re[1, 1] + Re[2, 2])
    vec = ca.vertcat(Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1]) / (4 * w)
    Jr = 0.5 * ca.mtimes(w * ca.DM.eye(3) - skew(vec), ca.mtimes(R2.T, Jw1 - Jw2))
    ts = eq.torquescale
    return ca.vertcat(r, ts * vec), ca.vertcat(J, ts * Jr)
