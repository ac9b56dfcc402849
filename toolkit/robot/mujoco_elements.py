"""MuJoCo's passive, actuator, tendon and equality quantities next to the Robot's (a check).

MuJoCo's values are taken from ``mj_forward`` at a state and converted to the robot's
coordinates (forces ``T tau``, Jacobians ``J T^T``, accelerations ``T qacc + dT/dt qvel``, see
toolkit.robot.coordinates), so that they compare entry by entry with the Robot's methods.
"""

from __future__ import annotations

import mujoco
import numpy as np

from toolkit.robot.coordinates import velocity_map, velocity_map_rate

_EQUALITY = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)


def dense_rows(m: mujoco.MjModel, d: mujoco.MjData, name: str, rows: int) -> np.ndarray:
    """MuJoCo's ``ten_J`` or ``efc_J`` as a dense rows x nv array (sparse or dense storage)."""
    J = np.asarray(getattr(d, name))
    if J.size == rows * m.nv:
        return J.reshape(rows, m.nv).copy()
    src = m if name == "ten_J" else d
    out = np.zeros((rows, m.nv))
    if rows:
        mujoco.mju_sparse2dense(
            out, J, getattr(src, f"{name}_rownnz"), getattr(src, f"{name}_rowadr"),
            getattr(src, f"{name}_colind"),
        )  # fmt: skip
    return out


def mujoco_quantities(robot, qpos, qvel, ctrl=None) -> dict[str, np.ndarray]:
    """MuJoCo's quantities at a state, in the robot's coordinates.

    Keys: "q", "v", "passive_force" (qfrc_passive), "actuator_force" (qfrc_actuator),
    "acceleration" (qacc_smooth: no constraint forces), "tendon_lengths", "tendon_jacobian"
    (the robot's fixed tendons), "equality_residual", "equality_jacobian" (the equality rows
    of efc_pos and efc_J), "bias" (qfrc_bias as the robot's C v + g), "mass_matrix".

    Args:
        robot: a Robot loaded with Robot.from_mjcf.
        qpos: MuJoCo configuration.
        qvel: MuJoCo velocity.
        ctrl: controls (nu), zero by default.
    """
    m = robot.mj_model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = qpos, qvel
    if ctrl is not None:
        d.ctrl[:] = ctrl
    mujoco.mj_forward(m, d)
    T, rate = velocity_map(m, d.qpos), velocity_map_rate(m, d.qpos, d.qvel)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    ids = [t.index for t in robot.tendons]
    rows = [i for i in range(d.nefc) if int(d.efc_type[i]) == _EQUALITY]
    return {
        "q": robot.q_from_qpos(d.qpos),
        "v": robot.v_from_qvel(d.qpos, d.qvel),
        "passive_force": T @ d.qfrc_passive,
        "actuator_force": T @ d.qfrc_actuator,
        "acceleration": T @ d.qacc_smooth + rate,
        "bias": T @ d.qfrc_bias - T @ M @ T.T @ rate,
        "mass_matrix": T @ M @ T.T,
        "tendon_lengths": np.array(d.ten_length)[ids],
        "tendon_jacobian": dense_rows(m, d, "ten_J", m.ntendon)[ids] @ T.T,
        "equality_residual": np.array(d.efc_pos)[rows],
        "equality_jacobian": dense_rows(m, d, "efc_J", d.nefc)[rows] @ T.T,
    }


def element_errors(robot, qpos, qvel, ctrl=None) -> dict[str, float]:
    """Largest difference between the Robot's and MuJoCo's quantities at one state.

    Mass matrix and bias errors are relative to the largest entry of MuJoCo's mass matrix or
    bias forces; passive, actuator and acceleration errors to the largest entry of MuJoCo's
    value (or 1); lengths, residuals and Jacobians are absolute. Weld rotation rows are compared
    up to the sign of MuJoCo's error quaternion (see toolkit.robot.equality).
    """
    ref = mujoco_quantities(robot, qpos, qvel, ctrl)
    q, v = ref["q"], ref["v"]
    u = np.zeros(robot.nu) if ctrl is None else np.asarray(ctrl, float)
    act = ref["actuator_force"]
    passive = robot.passive_force(q, v)
    got = {
        "mass_matrix": robot.mass_matrix(q),
        "bias": robot.rnea(q, v, np.zeros(robot.nv)) + passive,
        "passive_force": passive,
        "acceleration": robot.forward_dynamics(q, v, act),
        "tendon_lengths": robot.tendon_lengths(q),
        "tendon_jacobian": robot.tendon_jacobian(q),
    }
    if all(a.dynamics == "none" for a in robot.actuators):
        got["actuator_force"] = robot.actuator_force(q, v, u)
    res, J = robot.equality_residual(q), robot.equality_jacobian(q)
    res, J = _weld_signs(robot, res, J, ref["equality_residual"])
    got["equality_residual"], got["equality_jacobian"] = res, J
    out = {}
    for key, value in got.items():
        err = np.abs(np.asarray(value) - ref[key])
        scale = 1.0
        if key in ("mass_matrix", "bias"):
            scale = max(
                np.abs(ref["mass_matrix"]).max(initial=0), np.abs(ref["bias"]).max(initial=0)
            )
            scale = max(scale, 1e-12)
        elif key in ("passive_force", "actuator_force", "acceleration"):
            scale = max(1.0, np.abs(ref[key]).max(initial=0.0))
        out[key] = float(err.max(initial=0.0) / scale)
    return out


def _weld_signs(robot, res, J, ref):
    """Flip a weld's rotation rows where MuJoCo's error quaternion has w < 0."""
    res, J, k = np.array(res, float), np.array(J, float), 0
    for e in robot.equalities:
        if not e.active:
            continue
        if e.kind == "weld":
            sl = slice(k + 3, k + 6)
            if np.abs(res[sl] + ref[sl]).max() < np.abs(res[sl] - ref[sl]).max():
                res[sl], J[sl] = -res[sl], -J[sl]
        k += e.rows
    return res, J
