"""Dry (Coulomb) friction as complementarity on a Phase: joint and tendon ``frictionloss``.

For each frictional element with velocity ``s = r . v`` (a joint: ``r`` a unit row; a fixed
tendon: its moment arms) and friction bound ``F > 0`` [N m] or [N], the helper adds phase-local
algebraic variables: the friction force ``f`` in ``[-F, F]`` and the positive and negative parts
of the velocity ``s+ >= 0``, ``s- >= 0`` with ``s = s+ - s-``, and the pairs

    0 <= s+  ⊥  f + F >= 0        (moving forward: f = -F)
    0 <= s-  ⊥  F - f >= 0        (moving backward: f = +F)

so that ``|f| < F`` only at rest. The joint force ``sum_i r_i f_i`` goes on the right-hand
side of the dynamics, ``M a + b = tau + friction``; with implicit Euler the force acts on the
velocity at the end of each step, as in MuJoCo's friction constraint (which is soft: it lets
the joint creep slowly at rest, where this model holds it).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from toolkit.errors import ProblemError
from toolkit.phase import Phase


class DryFrictionError(ProblemError):
    """Bad dry-friction input: sizes, non-positive bounds, nothing frictional."""


@dataclass(frozen=True)
class DryFriction:
    """What :func:`add_dry_friction` added to a phase.

    Attributes:
        torque: joint forces (nv) of the friction [N m] or [N], to add to the dynamics.
        force: friction force of each element (SX, k entries).
        forward: positive part of each element's velocity (SX, k entries).
        backward: negative part (SX, k entries).
        bounds: the friction bound of each element (k).
        names: the elements, for messages and plots.
    """

    torque: ca.SX
    force: ca.SX
    forward: ca.SX
    backward: ca.SX
    bounds: np.ndarray
    names: tuple[str, ...]


def add_dry_friction(
    phase: Phase,
    rows: ArrayLike,
    v: ca.SX,
    bounds: ArrayLike,
    name: str | None = None,
    labels: tuple[str, ...] = (),
) -> DryFriction:
    """Add dry friction on the velocities ``rows @ v`` to a phase.

    Args:
        phase: the phase (its problem gets the phase-local variables ``<name>_f``,
            ``<name>_fwd``, ``<name>_bwd``).
        rows: k x nv matrix of the frictional velocities (unit rows for joints).
        v: the joint velocity (nv SX, e.g. a state of the problem).
        bounds: friction bound of each row [N m] or [N], all > 0.
        name: prefix of the variables (default ``<phase>_dry``).
        labels: a name per row (default ``row<i>``).

    Returns:
        The friction's joint force and variables.

    Raises:
        DryFrictionError: sizes that do not match, bounds not finite and positive, no rows.
    """
    R = np.atleast_2d(np.asarray(rows, dtype=float))
    F = np.asarray(bounds, dtype=float).reshape(-1)
    k, nv = R.shape
    if k == 0:
        raise DryFrictionError("dry friction: no frictional rows")
    if v.numel() != nv:
        raise DryFrictionError(f"dry friction: v has {v.numel()} entries, rows have {nv} columns")
    if F.size != k or not np.all(np.isfinite(F)) or np.any(F <= 0):
        raise DryFrictionError(f"dry friction: {k} finite positive bounds needed, got {F.tolist()}")
    if labels and len(labels) != k:
        raise DryFrictionError(f"dry friction: {len(labels)} labels for {k} rows")
    name = name or f"{phase.name}_dry"
    f = phase.algebraic(f"{name}_f", k, lb=-F, ub=F, guess=np.zeros(k))
    fwd = phase.algebraic(f"{name}_fwd", k, lb=0.0, ub=np.inf, guess=np.zeros(k))
    bwd = phase.algebraic(f"{name}_bwd", k, lb=0.0, ub=np.inf, guess=np.zeros(k))
    phase.equation(ca.mtimes(ca.DM(R), ca.reshape(v, nv, 1)) - (fwd - bwd))
    phase.complementarity((f"{name}_fwd", "lower"), (f"{name}_f", "lower"))
    phase.complementarity((f"{name}_bwd", "lower"), (f"{name}_f", "upper"))
    torque = ca.mtimes(ca.DM(R).T, f)
    names = tuple(labels) or tuple(f"row{i}" for i in range(k))
    return DryFriction(torque, f, fwd, bwd, F, names)


def add_robot_dry_friction(phase: Phase, robot, v: ca.SX, name: str | None = None) -> DryFriction:
    """Add a robot's joint and fixed-tendon ``frictionloss`` to a phase.

    Args:
        phase: the phase.
        robot: a toolkit.robot.Robot (its ``frictionloss`` and ``tendons``).
        v: the robot's velocity (nv SX).
        name: prefix of the variables (default ``<phase>_dry``).

    Raises:
        DryFrictionError: the robot has no dry friction.
    """
    rows, bounds, labels = [], [], []
    joint_of_dof = _dof_joint_names(robot)
    for i, F in enumerate(robot.frictionloss):
        if F > 0:
            row = np.zeros(robot.nv)
            row[i] = 1.0
            rows.append(row)
            bounds.append(F)
            labels.append(joint_of_dof[i])
    for t in robot.tendons:
        if t.frictionloss > 0:
            rows.append(t.moment)
            bounds.append(t.frictionloss)
            labels.append(f"tendon {t.name}")
    if not rows:
        raise DryFrictionError(f"{robot.source} has no joint or tendon frictionloss")
    return add_dry_friction(phase, np.array(rows), v, bounds, name, tuple(labels))


def _dof_joint_names(robot) -> list[str]:
    m = robot.mj_model
    if m is None:
        return [f"dof{i}" for i in range(robot.nv)]
    return [m.joint(int(m.dof_jntid[i])).name for i in range(m.nv)]
