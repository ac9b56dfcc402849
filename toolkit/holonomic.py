"""A robot's equality constraints (joint, tendon, connect, weld) as holonomic rows on a Phase."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.errors import ProblemError
from toolkit.phase import Phase


class HolonomicError(ProblemError):
    """The robot has no active equality constraint to add."""


@dataclass(frozen=True)
class Holonomic:
    """What :func:`add_equality_constraints` added to a phase.

    Attributes:
        torque: joint forces ``J(q)^T lam`` (nv) [N m] or [N], for ``M a + b = tau + torque``.
        force: the constraint forces ``lam`` (one per row; N or N m).
        residual: the residual rows ``c(q)`` held at zero at every node.
        rows: the names of the equalities, one per row.
    """

    torque: ca.SX
    force: ca.SX
    residual: ca.SX
    rows: tuple[str, ...]


def add_equality_constraints(phase: Phase, robot, q: ca.SX, name: str | None = None) -> Holonomic:
    """Hold a robot's active equalities ``c(q) = 0`` at every node with forces ``J^T lam``.

    The constraint force is a phase-local algebraic variable ``<name>`` (default
    ``<phase>_eq``, one entry per row of ``robot.equality_residual``); the caller adds
    ``torque`` to the right-hand side of the dynamics. With implicit Euler the position-level
    constraint at every node keeps the velocities consistent (``J v -> 0``).

    Raises:
        HolonomicError: the robot has no active equality.
    """
    active = [e for e in robot.equalities if e.active]
    if not active:
        raise HolonomicError(f"{robot.source} has no active equality constraint")
    c = robot.equality_residual(q)
    lam = phase.algebraic(name or f"{phase.name}_eq", c.numel(), guess=np.zeros(c.numel()))
    phase.equation(c)
    rows = tuple(f"{e.name}[{k}]" if e.rows > 1 else e.name for e in active for k in range(e.rows))
    return Holonomic(ca.mtimes(robot.equality_jacobian(q).T, lam), lam, c, rows)
