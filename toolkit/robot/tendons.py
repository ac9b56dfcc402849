"""Fixed tendons of a MuJoCo model: lengths linear in the joint positions, their passive forces.

A fixed tendon's length is ``L(q) = sum_k coef_k q[i_k]`` over hinge and slide joints, its
moment arms (``ten_J``) the constant row ``dL/dv``; MuJoCo's tendon spring is a dead-band
spring (no force while ``lengthspring[0] <= L <= lengthspring[1]``), its damper acts on the
tendon velocity ``J v``; both map to joint forces through ``J^T``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np

_WRAP_JOINT = int(mujoco.mjtWrap.mjWRAP_JOINT)


@dataclass(frozen=True)
class FixedTendon:
    """One fixed tendon, in the robot's coordinates (hinge and slide: q, v = qpos, qvel).

    Attributes:
        name: the tendon's name.
        index: MuJoCo tendon id.
        joints: names of the joints it couples.
        qpos_index: index in q of each joint.
        coef: coefficient of each joint [m/rad] or [-].
        moment: the nv moment arms ``dL/dv`` (MuJoCo's ``ten_J`` row).
        limited: whether ``range`` bounds the length.
        range: (lo, hi) length limits [m] or [rad].
        stiffness: spring stiffness [N/m] or [N m/rad].
        lengthspring: dead band (lo, hi) of the spring [m].
        damping: damper [N s/m].
        frictionloss: dry friction [N] (a constraint; see toolkit.dry_friction).
        length0: length at qpos0 (reference of tendon equalities).
    """

    name: str
    index: int
    joints: tuple[str, ...]
    qpos_index: tuple[int, ...]
    coef: tuple[float, ...]
    moment: np.ndarray
    limited: bool
    range: tuple[float, float]
    stiffness: float
    lengthspring: tuple[float, float]
    damping: float
    frictionloss: float
    length0: float

    def length(self, q):
        """Tendon length [m] (numbers or casadi) of a configuration q."""
        return sum(c * q[i] for c, i in zip(self.coef, self.qpos_index, strict=True))

    def passive_tension(self, length, velocity, spring: bool = True, damper: bool = True):
        """Tension [N] of the tendon's spring (dead band) and damper at a length and velocity."""
        lo, hi = self.lengthspring
        out = 0.0
        if spring and self.stiffness:
            out = self.stiffness * (ca.fmin(hi - length, 0.0) + ca.fmax(lo - length, 0.0))
        if damper and self.damping:
            out = out - self.damping * velocity
        return out


def is_fixed(m: mujoco.MjModel, t: int) -> bool:
    """Whether every wrap of MuJoCo tendon t is a joint (a fixed tendon)."""
    adr, num = int(m.tendon_adr[t]), int(m.tendon_num[t])
    return num > 0 and all(int(m.wrap_type[adr + k]) == _WRAP_JOINT for k in range(num))


def read_fixed_tendons(m: mujoco.MjModel) -> list[FixedTendon]:
    """The fixed tendons of a compiled model (spatial tendons are left out)."""
    out = []
    for t in range(m.ntendon):
        if not is_fixed(m, t):
            continue
        adr, num = int(m.tendon_adr[t]), int(m.tendon_num[t])
        ids = [int(m.wrap_objid[adr + k]) for k in range(num)]
        coef = tuple(float(m.wrap_prm[adr + k]) for k in range(num))
        moment = np.zeros(m.nv)
        for j, c in zip(ids, coef, strict=True):
            moment[int(m.jnt_dofadr[j])] += c
        out.append(
            FixedTendon(
                name=m.tendon(t).name or f"tendon{t}",
                index=t,
                joints=tuple(m.joint(j).name for j in ids),
                qpos_index=tuple(int(m.jnt_qposadr[j]) for j in ids),
                coef=coef,
                moment=moment,
                limited=bool(m.tendon_limited[t]),
                range=(float(m.tendon_range[t, 0]), float(m.tendon_range[t, 1])),
                stiffness=float(m.tendon_stiffness[t]),
                lengthspring=(
                    float(m.tendon_lengthspring[t, 0]),
                    float(m.tendon_lengthspring[t, 1]),
                ),
                damping=float(m.tendon_damping[t]),
                frictionloss=float(m.tendon_frictionloss[t]),
                length0=float(m.tendon_length0[t]),
            )
        )
    return out
