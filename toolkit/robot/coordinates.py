"""MuJoCo qpos/qvel <-> Pinocchio q/v for a pin.Model built from the same MjModel.

Hinge and slide joints use the same numbers in both. A ball joint stores its quaternion
(w, x, y, z) in MuJoCo and (x, y, z, w) in Pinocchio, with the same angular velocity (body
frame). A free joint stores position then quaternion (w, x, y, z) in MuJoCo, position then
(x, y, z, w) in Pinocchio; its MuJoCo velocity is (linear velocity of the body origin in the
world frame, angular velocity in the body frame), Pinocchio's is (linear velocity in the body
frame, angular velocity in the body frame): ``v_lin = R^T qvel_lin`` with R the body's world
rotation.
"""

from __future__ import annotations

import mujoco
import numpy as np

from toolkit.errors import ShapeError

_BALL, _FREE = mujoco.mjtJoint.mjJNT_BALL, mujoco.mjtJoint.mjJNT_FREE


def _vector(x, n: int, what: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float).reshape(-1)
    if arr.size != n:
        raise ShapeError(f"{what} has {arr.size} elements, expected {n}")
    return arr


def _quaternions(m: mujoco.MjModel) -> list[int]:
    """Addresses in qpos of every quaternion (w first in MuJoCo)."""
    out = []
    for j in range(m.njnt):
        kind, adr = int(m.jnt_type[j]), int(m.jnt_qposadr[j])
        if kind == _BALL:
            out.append(adr)
        elif kind == _FREE:
            out.append(adr + 3)
    return out


def q_from_qpos(m: mujoco.MjModel, qpos) -> np.ndarray:
    """Pinocchio configuration of a MuJoCo qpos (quaternions w, x, y, z -> x, y, z, w)."""
    q = _vector(qpos, m.nq, "qpos").copy()
    for a in _quaternions(m):
        q[a : a + 4] = np.r_[q[a + 1 : a + 4], q[a]]
    return q


def qpos_from_q(m: mujoco.MjModel, q) -> np.ndarray:
    """MuJoCo qpos of a Pinocchio configuration (quaternions x, y, z, w -> w, x, y, z)."""
    qpos = _vector(q, m.nq, "q").copy()
    for a in _quaternions(m):
        qpos[a : a + 4] = np.r_[qpos[a + 3], qpos[a : a + 3]]
    return qpos


def _free_rotations(m: mujoco.MjModel, qpos: np.ndarray):
    for j in range(m.njnt):
        if int(m.jnt_type[j]) == _FREE:
            a, dof = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
            R = np.zeros(9)
            quat = qpos[a + 3 : a + 7] / np.linalg.norm(qpos[a + 3 : a + 7])
            mujoco.mju_quat2Mat(R, quat)
            yield dof, R.reshape(3, 3)


def velocity_map(m: mujoco.MjModel, qpos) -> np.ndarray:
    """The nv x nv matrix T with v = T qvel at the MuJoCo configuration qpos.

    Forces map the other way: a generalized force tau in Pinocchio's coordinates is
    ``T^T tau`` in MuJoCo's, and ``M_mujoco = T^T M_pinocchio T``.
    """
    T = np.eye(m.nv)
    for dof, R in _free_rotations(m, _vector(qpos, m.nq, "qpos")):
        T[dof : dof + 3, dof : dof + 3] = R.T
    return T


def v_from_qvel(m: mujoco.MjModel, qpos, qvel) -> np.ndarray:
    """Pinocchio velocity of a MuJoCo qvel at the MuJoCo configuration qpos."""
    return velocity_map(m, qpos) @ _vector(qvel, m.nv, "qvel")


def qvel_from_v(m: mujoco.MjModel, qpos, v) -> np.ndarray:
    """MuJoCo qvel of a Pinocchio velocity at the MuJoCo configuration qpos."""
    return velocity_map(m, qpos).T @ _vector(v, m.nv, "v")  # T is orthogonal


def velocity_map_rate(m: mujoco.MjModel, qpos, qvel) -> np.ndarray:
    """dT/dt qvel (nv,): the part of Pinocchio's acceleration not in T qacc.

    For a free joint ``d/dt (R^T v_world) = R^T a_world - omega x (R^T v_world)``.
    """
    qvel = _vector(qvel, m.nv, "qvel")
    out = np.zeros(m.nv)
    for dof, R in _free_rotations(m, _vector(qpos, m.nq, "qpos")):
        out[dof : dof + 3] = -np.cross(qvel[dof + 3 : dof + 6], R.T @ qvel[dof : dof + 3])
    return out
