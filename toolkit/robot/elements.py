"""MuJoCo model elements beyond rigid bodies, read for the Robot: springs, tendons, actuators.

:class:`Elements` holds what :meth:`Robot.from_mjcf` reads of a compiled model besides the
kinematic tree: joint springs (``stiffness``, ``springref``), dry friction (``frictionloss``,
a constraint the dynamics leave out; see toolkit.dry_friction), fixed tendons, actuators and
equality constraints. :class:`RobotElements` is the part of :class:`toolkit.robot.Robot` that
turns them into casadi functions. Semantics and what is refused: docs/mjcf_elements.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import mujoco
import numpy as np
import pinocchio as pin

from toolkit.errors import ModelError
from toolkit.robot import equality as eqmod
from toolkit.robot.actuators import Actuator, read_actuators
from toolkit.robot.from_mujoco import disabled
from toolkit.robot.tendons import FixedTendon, read_fixed_tendons

_HINGE_SLIDE = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


@dataclass
class Elements:
    """Passive and coupling elements of a robot (all empty for a URDF or a bare pin.Model).

    Attributes:
        springs: (q index, v index, stiffness [N m/rad] or [N/m], springref) per sprung joint.
        frictionloss: dry friction [N m] or [N] per degree of freedom (nv).
        tendons: the fixed tendons.
        actuators: the actuators (joint and fixed-tendon transmissions).
        equalities: the equality constraints (joint, tendon, connect, weld).
        actuator_clamp: (v index, lo, hi) of joints whose total actuator force is clamped.
        tendon_springs: whether tendon springs act (MuJoCo's spring flag).
        tendon_dampers: whether tendon dampers act (MuJoCo's damper flag).
    """

    springs: list[tuple[int, int, float, float]] = field(default_factory=list)
    frictionloss: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tendons: list[FixedTendon] = field(default_factory=list)
    actuators: list[Actuator] = field(default_factory=list)
    equalities: list[eqmod.Equality] = field(default_factory=list)
    actuator_clamp: list[tuple[int, float, float]] = field(default_factory=list)
    tendon_springs: bool = True
    tendon_dampers: bool = True


def read_elements(m: mujoco.MjModel, model: pin.Model, ignore: Sequence[str] = ()) -> Elements:
    """Read the springs, dry friction, fixed tendons, actuators and equalities of a model.

    Args:
        m: the compiled model (unsupported parts already refused or ignored).
        model: the pin.Model built from it (for the frames of connect and weld equalities).
        ignore: ignore keys; "frictionloss" leaves the dry friction out (zero).
    """
    springs = []
    if not disabled(m, "SPRING"):
        for j in range(m.njnt):
            if int(m.jnt_type[j]) in _HINGE_SLIDE and m.jnt_stiffness[j]:
                iq = int(m.jnt_qposadr[j])
                springs.append(
                    (iq, int(m.jnt_dofadr[j]), float(m.jnt_stiffness[j]), float(m.qpos_spring[iq]))
                )
    friction = np.array(m.dof_frictionloss, dtype=float)
    if disabled(m, "FRICTIONLOSS") or "frictionloss" in ignore:
        friction[:] = 0.0
    tendons = read_fixed_tendons(m)
    if disabled(m, "FRICTIONLOSS") or "frictionloss" in ignore:
        tendons = [_no_friction(t) for t in tendons]
    clamp = [
        (int(m.jnt_dofadr[j]), float(m.jnt_actfrcrange[j, 0]), float(m.jnt_actfrcrange[j, 1]))
        for j in range(m.njnt)
        if m.jnt_actfrclimited[j] and int(m.jnt_type[j]) in _HINGE_SLIDE
    ]
    actuators = [] if "actuator" in ignore else read_actuators(m, tendons)
    equalities = [] if "equality" in ignore else eqmod.read_equalities(m, model, tendons)
    return Elements(
        springs, friction, tendons, actuators, equalities, clamp,
        tendon_springs=not disabled(m, "SPRING"), tendon_dampers=not disabled(m, "DAMPER"),
    )  # fmt: skip


def _no_friction(t: FixedTendon) -> FixedTendon:
    from dataclasses import replace

    return replace(t, frictionloss=0.0)


class RobotElements:
    """Methods of :class:`toolkit.robot.Robot` on springs, tendons, actuators and equalities.

    Expects ``self.elements``, ``self.tree``, ``self.nq``, ``self.nv`` and ``self._call``.
    """

    elements: Elements

    # ------------------------------------------------------------------ what was read

    @property
    def tendons(self) -> list[FixedTendon]:
        """The fixed tendons (lengths linear in q)."""
        return list(self.elements.tendons)

    @property
    def actuators(self) -> list[Actuator]:
        """The actuators, in MuJoCo's order (their index is their entry of ``ctrl``)."""
        return list(self.elements.actuators)

    @property
    def equalities(self) -> list[eqmod.Equality]:
        """The equality constraints (all, active or not at the start)."""
        return list(self.elements.equalities)

    @property
    def frictionloss(self) -> np.ndarray:
        """Dry joint friction [N m] or [N] per degree of freedom (not in rnea: a constraint)."""
        f = self.elements.frictionloss
        return f.copy() if f.size else np.zeros(self.nv)

    @property
    def nu(self) -> int:
        """Number of actuators (MuJoCo's nu)."""
        return len(self.elements.actuators)

    def elements_summary(self) -> str:
        """Counts of the elements present, e.g. ', 2 springs, 1 tendon' (empty when none)."""
        el = self.elements
        counts = (
            ("spring", len(el.springs)), ("dry-friction dof", int((el.frictionloss > 0).sum())),
            ("tendon", len(el.tendons)), ("equality", len(el.equalities)),
            ("actuator", len(el.actuators)),
        )  # fmt: skip
        parts = [f"{n} {w}{'' if n == 1 else 's'}" for w, n in counts if n]
        return "".join(f", {p}" for p in parts).replace("equalitys", "equalities")

    def tendon_limits(self) -> np.ndarray:
        """Length limits (ntendon x 2) [m] or [rad] of the fixed tendons, +-inf if unlimited."""
        rows = [t.range if t.limited else (-np.inf, np.inf) for t in self.elements.tendons]
        return np.array(rows, dtype=float).reshape(-1, 2)

    def actuator_moments(self) -> np.ndarray:
        """Matrix (nv x nu) of joint forces per unit actuator force (constant here)."""
        cols = [a.moment for a in self.elements.actuators]
        return np.array(cols).T if cols else np.zeros((self.nv, 0))

    def actuator_force_limits(self) -> np.ndarray:
        """Bounds (nu x 2) [N] or [N m] of each actuator force (forcerange, else gain x ctrl)."""
        out = []
        for a in self.elements.actuators:
            lo, hi = a.forcerange
            if not np.isfinite([lo, hi]).all() and a.kind == "motor":
                ends = a.gain[0] * np.array(a.ctrlrange)
                lo, hi = max(lo, ends.min()), min(hi, ends.max())
            out.append((lo, hi))
        return np.array(out).reshape(-1, 2)

    # ------------------------------------------------------------------ casadi expressions

    def _passive_extra(self, q: ca.SX, v: ca.SX) -> ca.SX:
        """Passive joint forces the rigid-body tree leaves out: joint and tendon springs."""
        el = self.elements
        f = ca.SX.zeros(self.nv)
        for iq, iv, k, ref in el.springs:
            f[iv] -= k * (q[iq] - ref)
        for t in el.tendons:
            J = ca.DM(t.moment)
            tension = t.passive_tension(
                t.length(q), ca.dot(J, v), el.tendon_springs, el.tendon_dampers
            )
            if not isinstance(tension, float):
                f += J * tension
        return f

    def _element_function(self, kind: str, q: ca.SX, v: ca.SX) -> tuple[list, list] | None:
        """(inputs, outputs) of the element functions, or None for another kind."""
        el = self.elements
        if kind == "passive_force":
            return [q, v], [self._passive_extra(q, v) - ca.DM(self.tree.damping) * v]
        if kind == "tendon_length":
            return [q], [ca.vertcat(*[t.length(q) for t in el.tendons]) if el.tendons else
                         ca.SX.zeros(0, 1)]  # fmt: skip
        if kind == "tendon_jacobian":
            rows = [ca.DM(t.moment).T for t in el.tendons]
            return [q], [ca.SX(ca.vertcat(*rows)) if rows else ca.SX.zeros(0, self.nv)]
        if kind == "actuator_force":
            u = ca.SX.sym("ctrl", self.nu)
            tau = ca.SX.zeros(self.nv)
            for k, a in enumerate(el.actuators):
                tau += ca.DM(a.moment) * a.force(q, v, u[k])
            for iv, lo, hi in el.actuator_clamp:
                tau[iv] = ca.fmin(ca.fmax(tau[iv], lo), hi)
            return [q, v, u], [tau]
        if kind in ("equality_residual", "equality_jacobian"):
            parts = [eqmod.residual_and_jacobian(e, self.tree, q) for e in el.equalities]
            parts = [p for p, e in zip(parts, el.equalities, strict=True) if e.active]
            k = 0 if kind == "equality_residual" else 1
            empty = ca.SX.zeros(0, self.nv if k else 1)
            out = ca.vertcat(*[p[k] for p in parts]) if parts else empty
            return [q], [out]
        return None

    # ------------------------------------------------------------------ public methods

    def passive_force(self, q, v):
        """MuJoCo's ``qfrc_passive`` [N m] / [N]: joint and tendon springs and dampers.

        Fluid forces and gravity compensation, also passive in MuJoCo, are refused on loading.

        ``rnea`` already includes it (``rnea = M a + C v + g - passive_force``); add it yourself
        only where you write the dynamics from the mass matrix and bias forces.
        """
        return self._call("passive_force", [(q, self.nq, "q"), (v, self.nv, "v")])[0]

    def tendon_lengths(self, q):
        """Lengths [m] or [rad] of the fixed tendons (MuJoCo's ``ten_length``)."""
        return self._call("tendon_length", [(q, self.nq, "q")])[0]

    def tendon_jacobian(self, q):
        """Moment arms (ntendon x nv) of the fixed tendons (MuJoCo's ``ten_J``, constant)."""
        return self._call("tendon_jacobian", [(q, self.nq, "q")])[0]

    def actuator_force(self, q, v, ctrl):
        """Joint forces [N m] / [N] of the actuators for a control (MuJoCo's ``qfrc_actuator``).

        Controls are clamped to ``ctrlrange`` and forces to ``forcerange`` as MuJoCo does.

        Raises:
            ModelError: an actuator has activation dynamics (its force follows ``act``).
        """
        dyn = [a.name for a in self.elements.actuators if a.dynamics != "none"]
        if dyn:
            raise ModelError(f"actuators {dyn} have activation dynamics: their force follows act")
        args = [(q, self.nq, "q"), (v, self.nv, "v"), (ctrl, self.nu, "ctrl")]
        return self._call("actuator_force", args)[0]

    def actuator_ctrl(self, q, v, force) -> np.ndarray:
        """Controls (nu) that make each actuator produce a force [N] or [N m] at (q, v).

        The inverse of the actuator's gain and bias, ``ctrl = (f - bias) / gain``, before the
        clamps: a ctrl outside ``ctrlrange`` or a force outside ``forcerange`` will be clamped
        by MuJoCo (compare with ``actuator_force``). Numbers only.

        Raises:
            ModelError: an actuator has activation dynamics or a zero gain at this state.
        """
        q, v = np.asarray(q, float).reshape(-1), np.asarray(v, float).reshape(-1)
        force = np.asarray(force, float).reshape(-1)
        if force.size != self.nu:
            raise ModelError(f"force has {force.size} entries, expected {self.nu} (nu)")
        out = np.zeros(self.nu)
        for k, a in enumerate(self.elements.actuators):
            if a.dynamics != "none":
                raise ModelError(f"actuator '{a.name}' has activation dynamics")
            l, ldot = a.length(q), float(a.moment @ v)
            gain = a.gain[0] + a.gain[1] * l + a.gain[2] * ldot
            if gain == 0:
                raise ModelError(f"actuator '{a.name}' has zero gain at this state")
            out[k] = (force[k] - (a.bias[0] + a.bias[1] * l + a.bias[2] * ldot)) / gain
        return out

    def ctrl_for_torque(self, q, v, tau) -> np.ndarray:
        """Controls (nu) whose actuator forces give the joint forces tau (least squares).

        Solves ``actuator_moments() f = tau`` (exact where the actuators span tau, e.g. one
        per arm joint) and inverts each actuator's gain and bias (:meth:`actuator_ctrl`), so
        that a torque plan can drive the model's own actuators (servos included).
        """
        tau = np.asarray(tau, float).reshape(-1)
        f, *_ = np.linalg.lstsq(self.actuator_moments(), tau, rcond=None)
        return self.actuator_ctrl(q, v, f)

    def equality_residual(self, q):
        """Residuals of the active equality constraints, stacked (MuJoCo's equality efc_pos)."""
        return self._call("equality_residual", [(q, self.nq, "q")])[0]

    def equality_jacobian(self, q):
        """Jacobian (rows x nv) of ``equality_residual`` with respect to v (equality efc_J).

        A task adds the constraint force ``lam`` (an algebraic variable with one entry per
        row) as ``M a + b = tau + J^T lam``, and ``equality_residual(q) = 0``.
        """
        return self._call("equality_jacobian", [(q, self.nq, "q")])[0]
