"""Named blocks of variables (states, controls, algebraic, parameters, constants, signals)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from toolkit.errors import ProblemError, ShapeError

KINDS = ("state", "control", "algebraic", "parameter", "constant", "signal")


def as_column(value: ArrayLike, n: int, what: str, allow_nan: bool = False) -> np.ndarray:
    """Broadcast a scalar or a length-n sequence to a float vector of length n.

    Args:
        value: scalar or sequence.
        n: wanted length.
        what: name used in error messages.
        allow_nan: accept NaN entries (they mark free initial values); inf is still refused.

    Returns:
        A float array of shape (n,).

    Raises:
        ShapeError: if the length does not match.
        ProblemError: if a value is None, NaN (unless allowed) or, with ``allow_nan``, inf.
    """
    if value is None:
        raise ProblemError(f"{what}: a value is required")
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1 and n != 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise ShapeError(f"{what}: expected {n} values, got {arr.size}")
    if allow_nan:
        if np.isinf(arr).any():
            raise ProblemError(f"{what}: contains inf (NaN marks a free entry)")
    elif np.isnan(arr).any():
        raise ProblemError(f"{what}: contains NaN")
    return arr


@dataclass
class Block:
    """A named block of variables of one kind.

    Attributes:
        name: unique name within the problem.
        kind: one of ``KINDS``.
        size: number of scalar entries.
        sym: casadi SX column symbol.
        lb: lower bounds (n,).
        ub: upper bounds (n,).
        guess: initial guess: None, or an array broadcastable to (n,) or a trajectory (K, n).
        initial: initial values for states (NaN entries are free), else None.
        value: default numeric value for constants.
        der: symbol of the time derivative (states only).
        phase: name of the phase owning a phase-local algebraic block, else None.
    """

    name: str
    kind: str
    size: int
    sym: ca.SX
    lb: np.ndarray
    ub: np.ndarray
    guess: object = None
    initial: np.ndarray | None = None
    value: np.ndarray | None = None
    der: ca.SX | None = None
    phase: str | None = None


def new_block(
    name: str,
    kind: str,
    size: int,
    lb: ArrayLike = -np.inf,
    ub: ArrayLike = np.inf,
    guess: ArrayLike | None = None,
    phase: str | None = None,
) -> Block:
    """A checked Block with its symbol (and, for states, the derivative symbol).

    Raises:
        ProblemError: a name that is not an identifier, an unknown kind, lb > ub, a guess with
            NaN or inf.
        ShapeError: a size that is not a positive integer, bounds of the wrong length.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise ProblemError(f"variable name {name!r} must be a Python identifier")
    if kind not in KINDS:
        raise ProblemError(f"unknown variable kind {kind!r}")
    if not isinstance(size, (int, np.integer)) or size < 1:
        raise ShapeError(f"'{name}': size must be a positive integer, got {size!r}")
    lo = as_column(lb, size, f"'{name}' lb")
    hi = as_column(ub, size, f"'{name}' ub")
    if np.any(lo > hi):
        raise ProblemError(f"'{name}': lower bound above upper bound")
    if guess is not None:
        g = np.asarray(guess, dtype=float)
        if not np.all(np.isfinite(g)):
            raise ProblemError(f"'{name}': guess contains NaN or inf")
    blk = Block(name, kind, int(size), ca.SX.sym(name, int(size)), lo, hi, guess, phase=phase)
    if kind == "state":
        blk.der = ca.SX.sym(f"{name}_dot", int(size))
    return blk
