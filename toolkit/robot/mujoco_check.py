"""Consistency of a Pinocchio model with MuJoCo's compiled model: bodies, inertias, M, bias."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin

from toolkit.errors import ModelError
from toolkit.robot.from_mujoco import disabled, effective_gravity
from toolkit.robot.joints import flatten_joint

_MJ_KIND = {0: "free", 1: "ball", 2: "slide", 3: "hinge"}
_TOL = 1e-6  # [m], [rad], [kg], relative for inertias


@dataclass
class Correspondence:
    """How MuJoCo bodies and joints map onto a Pinocchio model.

    Attributes:
        body_frame: MuJoCo body id -> Pinocchio BODY frame id (bodies found by name).
        joint_parts: Pinocchio joint id -> list of (MuJoCo joint id, elementary JointSpec).
        problems: structural discrepancies found while matching (missing bodies, joint types).
    """

    body_frame: dict[int, int] = field(default_factory=dict)
    joint_parts: dict[int, list] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)


def _spec_matches(kind: str, spec) -> bool:
    ang = spec.S[3:, 0].any() if spec.S.shape[1] == 1 else True
    lin = spec.S[:3, 0].any() if spec.S.shape[1] == 1 else True
    return {
        "free": spec.kind == "free",
        "ball": spec.kind == "spherical",
        "slide": spec.kind == "screw" and not ang,
        "hinge": spec.kind in ("screw", "unbounded") and ang and not lin,
    }[kind]


def match(pin_model: pin.Model, mj_model: mujoco.MjModel) -> Correspondence:
    """Match MuJoCo bodies to Pinocchio body frames and MuJoCo joints to Pinocchio joints."""
    out = Correspondence()
    frames = {f.name: i for i, f in enumerate(pin_model.frames) if f.type == pin.FrameType.BODY}
    for b in range(1, mj_model.nbody):
        name = mj_model.body(b).name
        if name not in frames:
            out.problems.append(f"MuJoCo body '{name}' is missing from the Pinocchio model")
            continue
        out.body_frame[b] = frames[name]
        nj = int(mj_model.body_jntnum[b])
        if nj == 0:
            continue
        jid = pin_model.frames[frames[name]].parentJoint
        jname = pin_model.names[jid]
        mj_ids = list(range(mj_model.body_jntadr[b], mj_model.body_jntadr[b] + nj))
        kinds = [_MJ_KIND[int(mj_model.jnt_type[j])] for j in mj_ids]
        if jid == 0 or jid in out.joint_parts:
            out.problems.append(
                f"body '{name}' has joints {kinds} in MuJoCo but none of its own in Pinocchio"
            )
            continue
        try:
            specs = [s for _, s in flatten_joint(pin_model.joints[jid], jname)]
        except ModelError as exc:
            out.problems.append(str(exc))
            continue
        if len(specs) != nj or not all(map(_spec_matches, kinds, specs)):
            got = [s.kind for s in specs]
            out.problems.append(
                f"body '{name}': MuJoCo joints {kinds} but Pinocchio joint '{jname}' is {got}"
            )
            continue
        out.joint_parts[jid] = list(zip(mj_ids, specs, strict=True))
    if pin_model.nv != mj_model.nv:
        out.problems.append(f"Pinocchio nv = {pin_model.nv} but MuJoCo nv = {mj_model.nv}")
    return out


def mujoco_to_pinocchio_q(
    pin_model: pin.Model, mj_model: mujoco.MjModel, corr: Correspondence, qpos: np.ndarray
) -> np.ndarray:
    """Convert a MuJoCo qpos to a Pinocchio q (quaternions w,x,y,z -> x,y,z,w)."""
    q = pin.neutral(pin_model)
    for jid, parts in corr.joint_parts.items():
        for mj_j, spec in parts:
            a, i = int(mj_model.jnt_qposadr[mj_j]), spec.iq
            if spec.kind == "screw":
                q[i] = qpos[a]
            elif spec.kind == "unbounded":
                q[i : i + 2] = np.cos(qpos[a]), np.sin(qpos[a])
            elif spec.kind == "spherical":
                q[i : i + 4] = np.r_[qpos[a + 1 : a + 4], qpos[a]]
            else:  # free: MuJoCo stores the world pose of the body
                if pin_model.parents[jid] != 0:
                    raise ModelError(f"free joint '{pin_model.names[jid]}' is not at the top")
                quat = pin.Quaternion(*qpos[a + 3 : a + 7])  # w, x, y, z
                Mw = pin.SE3(quat.normalized().matrix(), qpos[a : a + 3])
                M = pin_model.jointPlacements[jid].inverse() * Mw
                q[i : i + 7] = pin.SE3ToXYZQUAT(M)
    return q


def _random_qpos(mj_model: mujoco.MjModel, rng: np.random.Generator) -> np.ndarray:
    qpos = mj_model.qpos0.copy()
    for j in range(mj_model.njnt):
        a, kind = int(mj_model.jnt_qposadr[j]), _MJ_KIND[int(mj_model.jnt_type[j])]
        if kind in ("hinge", "slide"):
            lo, hi = mj_model.jnt_range[j] if mj_model.jnt_limited[j] else (-1.0, 1.0)
            qpos[a] = rng.uniform(lo, hi)
        else:
            quat = rng.normal(size=4)
            off = 3 if kind == "free" else 0
            qpos[a + off : a + off + 4] = quat / np.linalg.norm(quat)
            if kind == "free":
                qpos[a : a + 3] = rng.uniform(-1, 1, 3)
    return qpos


def _kinematics_problems(pin_model, mj_model, corr, rng) -> list[str]:
    data, mjd = pin_model.createData(), mujoco.MjData(mj_model)
    for trial in range(4):
        qpos = mj_model.qpos0.copy() if trial == 0 else _random_qpos(mj_model, rng)
        mjd.qpos[:] = qpos
        mujoco.mj_kinematics(mj_model, mjd)
        pin.framesForwardKinematics(
            pin_model, data, mujoco_to_pinocchio_q(pin_model, mj_model, corr, qpos)
        )
        for b, f in corr.body_frame.items():
            M = data.oMf[f]
            dp = np.abs(M.translation - mjd.xpos[b]).max()
            dR = np.abs(M.rotation - mjd.xmat[b].reshape(3, 3)).max()
            if dp > _TOL or dR > _TOL:
                where = "the reference configuration" if trial == 0 else f"random qpos {trial}"
                return [
                    f"body '{mj_model.body(b).name}' is placed differently at {where}: "
                    f"position error {dp:.3g} m, rotation error {dR:.3g} "
                    "(joint axes, anchors or body placements differ)"
                ]
    return []


def mujoco_inertias(pin_model, mj_model, corr) -> dict[int, pin.Inertia]:
    """Spatial inertia each Pinocchio joint carries according to MuJoCo (welded bodies summed)."""
    data, mjd = pin_model.createData(), mujoco.MjData(mj_model)
    mujoco.mj_kinematics(mj_model, mjd)
    pin.forwardKinematics(
        pin_model, data, mujoco_to_pinocchio_q(pin_model, mj_model, corr, mj_model.qpos0)
    )
    out: dict[int, pin.Inertia] = {}
    for b, f in corr.body_frame.items():
        jid = pin_model.frames[f].parentJoint
        if jid == 0:
            continue
        R = mjd.ximat[b].reshape(3, 3)
        Iw = R @ np.diag(mj_model.body_inertia[b]) @ R.T
        inertia = pin.Inertia(float(mj_model.body_mass[b]), mjd.xipos[b].copy(), Iw)
        local = data.oMi[jid].actInv(inertia)
        out[jid] = out[jid] + local if jid in out else local
    return out


def compare_with_mujoco(pin_model: pin.Model, mj_model: mujoco.MjModel, seed: int = 0) -> list[str]:
    """List every discrepancy between a Pinocchio model and MuJoCo's model of the same MJCF.

    Checks: every MuJoCo body exists in Pinocchio (by name); every body's joints have the same
    types; body placements agree at the reference and at random configurations (joint axes,
    anchors); the mass, centre of mass and inertia carried by each joint; joint limits,
    damping and armature; gravity.

    Args:
        pin_model: the Pinocchio model.
        mj_model: MuJoCo's compiled model, the reference for what the MJCF means.
        seed: seed of the random configurations.

    Returns:
        Human-readable discrepancies, empty when the models agree.
    """
    corr = match(pin_model, mj_model)
    problems = list(corr.problems)
    g_pin, g_mj = pin_model.gravity.linear, effective_gravity(mj_model)
    if np.abs(g_pin - g_mj).max() > _TOL:
        problems.append(f"gravity {g_pin} in Pinocchio but {g_mj} in MuJoCo")
    if problems:
        return problems
    problems += _kinematics_problems(pin_model, mj_model, corr, np.random.default_rng(seed))
    names = {
        pin_model.frames[f].parentJoint: mj_model.body(b).name for b, f in corr.body_frame.items()
    }
    for jid, ref in mujoco_inertias(pin_model, mj_model, corr).items():
        got = pin_model.inertias[jid]
        scale = max(1.0, ref.mass)
        body = names.get(jid, pin_model.names[jid])
        if abs(got.mass - ref.mass) > _TOL * scale:
            problems.append(
                f"body '{body}': mass {got.mass:.6g} kg in Pinocchio, {ref.mass:.6g} kg in MuJoCo"
            )
        elif ref.mass > 0 and np.abs(got.lever - ref.lever).max() > _TOL:
            problems.append(f"body '{body}': centre of mass {got.lever} vs {ref.lever} in MuJoCo")
        elif np.abs(got.inertia - ref.inertia).max() > _TOL * max(1e-3, np.abs(ref.inertia).max()):
            problems.append(f"body '{body}': rotational inertia differs from MuJoCo's")
    problems += _joint_parameter_problems(pin_model, mj_model, corr)
    if not problems:
        problems += dynamics_problems(pin_model, mj_model, corr, np.random.default_rng(seed + 1))
    return problems


def _velocity_map(pin_model, mj_model, corr, qpos, qvel) -> tuple[np.ndarray, np.ndarray]:
    """T (nv x nv) with v = T qvel, and dT/dt qvel (free joints: linear velocity frame)."""
    T, rate = np.zeros((pin_model.nv, mj_model.nv)), np.zeros(pin_model.nv)
    for parts in corr.joint_parts.values():
        for mj_j, spec in parts:
            dof, iv, n = int(mj_model.jnt_dofadr[mj_j]), spec.iv, spec.nv
            T[iv : iv + n, dof : dof + n] = np.eye(n)
            if spec.kind == "free":
                a = int(mj_model.jnt_qposadr[mj_j])
                R = pin.Quaternion(*qpos[a + 3 : a + 7]).normalized().matrix()
                T[iv : iv + 3, dof : dof + 3] = R.T
                w, vl = qvel[dof + 3 : dof + 6], R.T @ qvel[dof : dof + 3]
                rate[iv : iv + 3] = -np.cross(w, vl)
    return T, rate


def dynamics_problems(pin_model, mj_model, corr, rng, states: int = 3) -> list[str]:
    """Mass matrix and bias forces (C v + g) of Pinocchio vs MuJoCo at random states.

    Compared in MuJoCo's coordinates (M_mj = T^T M T, b_mj = T^T (b + M dT/dt qvel)) to 1e-8
    of the largest entry (of MuJoCo's mass matrix, or of its bias forces if larger);
    the worst degree of freedom is named by its MuJoCo joint.
    """
    if mj_model.nv == 0:
        return []
    data, mjd = pin_model.createData(), mujoco.MjData(mj_model)
    M_mj = np.zeros((mj_model.nv, mj_model.nv))
    for trial in range(states):
        qpos = _random_qpos(mj_model, rng)
        qvel = rng.uniform(-1, 1, mj_model.nv)
        mjd.qpos[:], mjd.qvel[:] = qpos, qvel
        mujoco.mj_forward(mj_model, mjd)
        mujoco.mj_fullM(mj_model, mjd, M_mj)
        q = mujoco_to_pinocchio_q(pin_model, mj_model, corr, qpos)
        T, rate = _velocity_map(pin_model, mj_model, corr, qpos, qvel)
        M = pin.crba(pin_model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        b = pin.rnea(pin_model, data, q, T @ qvel, np.zeros(pin_model.nv)) + M @ rate
        pairs = (
            ("the mass matrix differs", T.T @ M @ T, M_mj),
            ("the bias forces differ", T.T @ b, mjd.qfrc_bias),
        )
        for what, got, ref in pairs:
            err = np.abs(got - ref)
            scale = max(np.abs(ref).max(), np.abs(M_mj).max(), 1e-12)
            if err.max() > 1e-8 * scale:
                dof = int(np.unravel_index(err.argmax(), err.shape)[0])
                joint = mj_model.joint(int(mj_model.dof_jntid[dof])).name
                return [
                    f"{what} from MuJoCo's at random state {trial}: error "
                    f"{err.max():.3g} (largest entry {scale:.3g}) at the dof of joint '{joint}' "
                    f"(body '{mj_model.body(int(mj_model.dof_bodyid[dof])).name}')"
                ]
    return []


def _joint_parameter_problems(pin_model, mj_model, corr) -> list[str]:
    out = []
    damping = mj_model.dof_damping * (not disabled(mj_model, "DAMPER"))
    for parts in corr.joint_parts.values():
        for mj_j, spec in parts:
            name = mj_model.joint(mj_j).name
            dof = int(mj_model.jnt_dofadr[mj_j])
            sl_v, sl_d = slice(spec.iv, spec.iv + spec.nv), slice(dof, dof + spec.nv)
            for what, pin_vals, mj_vals in (
                ("damping", pin_model.damping[sl_v], damping[sl_d]),
                ("armature", pin_model.armature[sl_v], mj_model.dof_armature[sl_d]),
            ):
                if np.abs(pin_vals - mj_vals).max() > _TOL:
                    out.append(
                        f"joint '{name}': {what} {pin_vals} in Pinocchio, {mj_vals} in MuJoCo"
                    )
            if spec.kind != "screw":
                continue
            lo, hi = pin_model.lowerPositionLimit[spec.iq], pin_model.upperPositionLimit[spec.iq]
            if mj_model.jnt_limited[mj_j]:
                mlo, mhi = mj_model.jnt_range[mj_j]
                if abs(lo - mlo) > _TOL or abs(hi - mhi) > _TOL:
                    out.append(f"joint '{name}': limits [{lo}, {hi}] vs [{mlo}, {mhi}] in MuJoCo")
            elif np.isfinite(lo) or np.isfinite(hi):
                out.append(f"joint '{name}': limits [{lo}, {hi}] but unlimited in MuJoCo")
    return out
