"""MuJoCo actuators on joints and fixed tendons: transmission, gear, ranges, gain and bias.

MuJoCo's force of an actuator without activation dynamics is
``f = gain * ctrl + bias``, ``gain = g0 + g1 l + g2 ldot`` (``gaintype`` fixed: g0 only),
``bias = b0 + b1 l + b2 ldot`` (``biastype`` none: 0), with ``ctrl`` clamped to ``ctrlrange``
and ``f`` to ``forcerange``; the actuator length is ``l = gear * qpos`` (joint) or
``gear * L(q)`` (fixed tendon), its velocity ``ldot = moment . v``, and the joint force is
``moment * f`` with ``moment = gear * dl/dv`` (clamped per joint by ``actuatorfrcrange``).
A ``motor`` is (gain, 0), a ``position`` servo (kp, -kp l - kv ldot), a ``velocity`` servo
(kv, -kv ldot).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np

from toolkit.robot.tendons import FixedTendon

_T, _G, _B, _D = mujoco.mjtTrn, mujoco.mjtGain, mujoco.mjtBias, mujoco.mjtDyn
_HINGE_SLIDE = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


@dataclass(frozen=True)
class Actuator:
    """One actuator of the MJCF (joint or fixed-tendon transmission).

    Attributes:
        name: actuator name.
        index: MuJoCo actuator id (its entry of ``ctrl``).
        transmission: "joint" or "tendon".
        target: name of the joint or tendon it drives.
        gear: the transmission's gear (first entry of MuJoCo's gear).
        moment: the nv joint forces per unit actuator force (``gear * dl/dv``).
        kind: "motor", "position", "velocity" or "general" (read from gain and bias).
        gaintype: "fixed" or "affine".
        gain: (g0, g1, g2) of the gain.
        biastype: "none" or "affine".
        bias: (b0, b1, b2) of the bias.
        ctrlrange: (lo, hi) of ctrl, (-inf, inf) when not limited.
        forcerange: (lo, hi) of the actuator force [N] or [N m], (-inf, inf) when not limited.
        dynamics: MuJoCo's dyntype ("none" unless the actuator has an activation state).
        qpos_index: indices in q of the transmission's joints.
        qpos_coef: coefficients of those joints in the actuator length (gear included).
    """

    name: str
    index: int
    transmission: str
    target: str
    gear: float
    moment: np.ndarray
    kind: str
    gaintype: str
    gain: tuple[float, float, float]
    biastype: str
    bias: tuple[float, float, float]
    ctrlrange: tuple[float, float]
    forcerange: tuple[float, float]
    dynamics: str
    qpos_index: tuple[int, ...]
    qpos_coef: tuple[float, ...]

    @property
    def kp(self) -> float:
        """Position gain of a position servo [N m/rad] (0 for other kinds)."""
        return self.gain[0] if self.kind == "position" else 0.0

    @property
    def kv(self) -> float:
        """Velocity gain of a position or velocity servo [N m s/rad] (0 for others)."""
        return -self.bias[2] if self.kind in ("position", "velocity") else 0.0

    def length(self, q):
        """Actuator length ``l`` (gear included) of a configuration q."""
        return sum(c * q[i] for c, i in zip(self.qpos_coef, self.qpos_index, strict=True))

    def force(self, q, v, ctrl, clamp_ctrl: bool = True):
        """Actuator force [N] or [N m] at (q, v) for a control (numbers or casadi).

        Args:
            q: configuration (nq).
            v: velocity (nv).
            ctrl: this actuator's control.
            clamp_ctrl: clamp ctrl to ctrlrange first (MuJoCo's default).
        """
        l = self.length(q)
        ldot = ca.dot(ca.DM(self.moment), v) if isinstance(v, ca.SX | ca.MX) else self.moment @ v
        if clamp_ctrl and np.isfinite(self.ctrlrange).any():
            ctrl = ca.fmin(ca.fmax(ctrl, self.ctrlrange[0]), self.ctrlrange[1])
        g0, g1, g2 = self.gain
        b0, b1, b2 = self.bias
        f = (g0 + g1 * l + g2 * ldot) * ctrl + b0 + b1 * l + b2 * ldot
        if np.isfinite(self.forcerange).any():
            f = ca.fmin(ca.fmax(f, self.forcerange[0]), self.forcerange[1])
        return f


def _kind(gaintype: int, biastype: int, gain, bias) -> str:
    if gaintype != int(_G.mjGAIN_FIXED):
        return "general"
    if biastype == int(_B.mjBIAS_NONE):
        return "motor"
    if bias[0] == 0 and bias[1] == -gain[0] and gain[0] != 0:
        return "position"
    if bias[0] == 0 and bias[1] == 0 and bias[2] == -gain[0] and gain[0] != 0:
        return "velocity"
    return "general"


def unsupported(m: mujoco.MjModel, fixed: set[int]) -> list[int]:
    """Actuators the toolkit cannot represent: other transmissions, gains, biases, damping."""
    out = []
    for a in range(m.nu):
        trn, target = int(m.actuator_trntype[a]), int(m.actuator_trnid[a, 0])
        ok = (
            trn in (int(_T.mjTRN_JOINT), int(_T.mjTRN_JOINTINPARENT))
            and int(m.jnt_type[target]) in _HINGE_SLIDE
        ) or (trn == int(_T.mjTRN_TENDON) and target in fixed)
        ok = ok and int(m.actuator_gaintype[a]) in (int(_G.mjGAIN_FIXED), int(_G.mjGAIN_AFFINE))
        ok = ok and int(m.actuator_biastype[a]) in (int(_B.mjBIAS_NONE), int(_B.mjBIAS_AFFINE))
        ok = ok and not m.actuator_damping[a].any() and not m.actuator_armature[a].any()
        if not ok:
            out.append(a)
    return out


def read_actuators(m: mujoco.MjModel, tendons: list[FixedTendon]) -> list[Actuator]:
    """The actuators of a compiled model (call after checking ``unsupported`` is empty)."""
    by_id = {t.index: t for t in tendons}
    clamp = not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL
    out = []
    for a in range(m.nu):
        trn, target = int(m.actuator_trntype[a]), int(m.actuator_trnid[a, 0])
        gear = float(m.actuator_gear[a, 0])
        if trn == int(_T.mjTRN_TENDON):
            t = by_id[target]
            kind, tname, moment = "tendon", t.name, gear * t.moment
            index, coef = t.qpos_index, tuple(gear * c for c in t.coef)
        else:
            kind, tname = "joint", m.joint(target).name
            moment = np.zeros(m.nv)
            moment[int(m.jnt_dofadr[target])] = gear
            index, coef = (int(m.jnt_qposadr[target]),), (gear,)
        gaintype, biastype = int(m.actuator_gaintype[a]), int(m.actuator_biastype[a])
        gain = tuple(float(x) for x in m.actuator_gainprm[a, :3])
        bias = tuple(float(x) for x in m.actuator_biasprm[a, :3])
        if gaintype == int(_G.mjGAIN_FIXED):
            gain = (gain[0], 0.0, 0.0)
        if biastype == int(_B.mjBIAS_NONE):
            bias = (0.0, 0.0, 0.0)
        inf = (-np.inf, np.inf)
        ctrl = tuple(map(float, m.actuator_ctrlrange[a])) if m.actuator_ctrllimited[a] else inf
        force = tuple(map(float, m.actuator_forcerange[a])) if m.actuator_forcelimited[a] else inf
        out.append(
            Actuator(
                name=m.actuator(a).name or f"actuator{a}",
                index=a,
                transmission=kind,
                target=tname,
                gear=gear,
                moment=moment,
                kind=_kind(gaintype, biastype, gain, bias),
                gaintype="fixed" if gaintype == int(_G.mjGAIN_FIXED) else "affine",
                gain=gain,
                biastype="none" if biastype == int(_B.mjBIAS_NONE) else "affine",
                bias=bias,
                ctrlrange=ctrl if clamp else inf,
                forcerange=force,
                dynamics=_D(int(m.actuator_dyntype[a])).name[6:].lower(),
                qpos_index=index,
                qpos_coef=coef,
            )
        )
    return out
