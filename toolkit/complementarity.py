"""Complementarity pairs, their relaxations (2a, 2b, penalty) and the δ homotopy schedule."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.errors import ProblemError, SolverOptionError

REFORMULATIONS = ("per_pair", "per_step", "penalty")
_ALIASES = {"2a": "per_pair", "2b": "per_step", "exact_penalty": "penalty"}


class Side(enum.Enum):
    """Which bound a side of a pair is measured from."""

    LOWER = "lower"
    UPPER = "upper"

    @staticmethod
    def parse(value) -> Side:
        """Parse "lower"/"upper" (or a Side)."""
        if isinstance(value, Side):
            return value
        try:
            return Side(str(value).lower())
        except ValueError as exc:
            raise ProblemError(
                f"complementarity side must be 'lower' or 'upper', got {value!r}"
            ) from exc


@dataclass(frozen=True)
class Pair:
    """One scalar pair ``0 <= [y_a]_σa − ν_a ⊥ [y_b]_σb − ν_b`` between algebraic entries.

    Attributes:
        a: name of the first algebraic block.
        ia: entry index in block a.
        side_a: bound side of a.
        bound_a: the bound value ν_a.
        b: name of the second block.
        ib: entry index in block b.
        side_b: bound side of b.
        bound_b: the bound value ν_b.
    """

    a: str
    ia: int
    side_a: Side
    bound_a: float
    b: str
    ib: int
    side_b: Side
    bound_b: float

    @property
    def alpha(self) -> float:
        """Sign α of the method: +1 when both sides use the same bound kind, −1 otherwise."""
        return 1.0 if self.side_a == self.side_b else -1.0

    def raw_product(self, ya, yb):
        """α · (y_a − ν_a) · (y_b − ν_b): non-negative when both sides are within bounds."""
        return self.alpha * (ya - self.bound_a) * (yb - self.bound_b)

    def sides(self, ya, yb):
        """The two non-negative distances to the bounds (a, b)."""
        da = ya - self.bound_a if self.side_a is Side.LOWER else self.bound_a - ya
        db = yb - self.bound_b if self.side_b is Side.LOWER else self.bound_b - yb
        return da, db


def _bound(blk, side: Side, i: int) -> float:
    val = blk.lb[i] if side is Side.LOWER else blk.ub[i]
    if not np.isfinite(val):
        raise ProblemError(
            f"complementarity: '{blk.name}'[{i}] has no finite {side.value} bound; "
            "a pair between algebraic variables is measured from a bound"
        )
    return float(val)


def pairs_from_bounds(blk_a, side_a: Side, blk_b, side_b: Side) -> list[Pair]:
    """Element-wise pairs between two bounded algebraic blocks of equal size."""
    if blk_a.size != blk_b.size:
        raise ProblemError(
            f"complementarity: '{blk_a.name}' has {blk_a.size} entries, '{blk_b.name}' {blk_b.size}"
        )
    if blk_a.name == blk_b.name:
        raise ProblemError(f"complementarity: '{blk_a.name}' paired with itself")
    return [
        Pair(
            blk_a.name,
            i,
            side_a,
            _bound(blk_a, side_a, i),
            blk_b.name,
            i,
            side_b,
            _bound(blk_b, side_b, i),
        )
        for i in range(blk_a.size)
    ]


def lift_expression_pair(blk_a, blk_b) -> list[Pair]:
    """Pairs between two lifted slack blocks (both measured from their lower bound 0)."""
    return pairs_from_bounds(blk_a, Side.LOWER, blk_b, Side.LOWER)


def normalize_reformulation(name: str) -> str:
    """Canonical reformulation name; accepts "2a", "2b", "per_pair", "per_step", "penalty"."""
    key = _ALIASES.get(str(name).lower(), str(name).lower())
    if key not in REFORMULATIONS:
        raise SolverOptionError(
            f"unknown complementarity reformulation {name!r}; choose from {REFORMULATIONS} "
            "(aliases 2a, 2b)"
        )
    return key


@dataclass
class Homotopy:
    """Schedule of the relaxation parameter δ over a sequence of warm-started solves.

    The field defaults (δ0 = 1, ×0.1) are the penalty form's default schedule; a
    :class:`~toolkit.options.SolveOptions` without a homotopy gives the relaxations (2a, 2b)
    δ0 = 1e-2, ×0.01 instead (:func:`toolkit.options.default_homotopy`, chosen by measurement).

    Attributes:
        delta0: first δ.
        factor: multiplier per step (0 < factor < 1).
        delta_min: smallest δ solved.
        tol: tolerance of the complementarity stop test (the scaled largest product of
            :func:`residuals`); a plan is only "solved" when it meets it.
        stop_early: the penalty form (exact once its weight is large enough) stops as soon
            as a solved step meets ``tol``; the relaxations (2a, 2b) always run down to
            ``delta_min``: they meet ``tol`` at δ = tol while their optimum still moves by
            O(δ) (an estimate biased by 1e-4 at δ = 1e-4).
        max_backtracks: on a failed step, retry from the last success with a larger δ
            (geometric midpoint towards the last successful δ) at most this many times in all.
        penalty_weight: for the penalty form the cost weight is ``penalty_weight / δ``.
        delta_floor: when the residual is still above ``tol`` after ``delta_min`` (a
            penalty weight too small, a relaxation Ipopt only meets to its feasibility
            tolerance), keep multiplying δ by ``factor`` down to this value; set it equal to
            ``delta_min`` to switch this off.
    """

    delta0: float = 1.0
    factor: float = 0.1
    delta_min: float = 1e-8
    tol: float = 1e-6
    stop_early: bool = True
    max_backtracks: int = 3
    penalty_weight: float = 1.0
    delta_floor: float = 1e-12

    def __post_init__(self):
        if not (self.delta0 > 0 and self.delta_min > 0 and self.delta_min <= self.delta0):
            raise SolverOptionError("homotopy: need 0 < delta_min <= delta0")
        if not 0 < self.factor < 1:
            raise SolverOptionError(f"homotopy: factor must be in (0, 1), got {self.factor}")
        if not 0 < self.delta_floor <= self.delta_min:
            raise SolverOptionError("homotopy: need 0 < delta_floor <= delta_min")
        if self.tol <= 0 or self.max_backtracks < 0 or self.penalty_weight <= 0:
            raise SolverOptionError("homotopy: tol and penalty_weight > 0, max_backtracks >= 0")

    def deltas(self) -> list[float]:
        """The nominal δ sequence δ0, δ0·f, ... down to delta_min (inclusive)."""
        return _geometric(self.delta0, self.factor, self.delta_min)

    def extension(self) -> list[float]:
        """δ values below delta_min tried while the residual is above tol."""
        return _geometric(self.delta_min, self.factor, self.delta_floor)[1:]


def _geometric(start: float, factor: float, stop: float) -> list[float]:
    out = [start]
    while out[-1] * factor >= stop * (1 - 1e-9):
        out.append(out[-1] * factor)
    if out[-1] > stop * (1 + 1e-9):
        out.append(stop)
    return out


def residuals(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Complementarity residuals of pair values; ``residual`` is the homotopy's stop test.

    The stop test is the largest product of the two sides, each side measured relative to
    its own size over all pairs but never below its absolute value::

        residual = max_i |a_i · b_i| / (max(1, ‖a‖∞) · max(1, ‖b‖∞))

    It is the quantity the relaxations bound (2a: α·a·b <= δ per pair, 2b: the sum per
    grid point), so a step solved at δ <= tol meets it whatever the pairs' degeneracy,
    while ``max |min(a, b)|`` only reaches sqrt(δ) where both sides vanish together (an
    exact MPCC point, a = b = 1e-4 at δ = 1e-8, would never count as reached). For a
    force ⊥ gap pair it is the work [J] the force could do across the gap (in units of
    the largest force and gap when those exceed 1). The same number is the reported
    ``max_complementarity_residual``.

    Args:
        a: first sides (distances to their bounds), any shape.
        b: second sides, same shape.

    Returns:
        ``residual`` (the stop test above), ``max_abs_product`` = max |a·b| and
        ``max_min`` = max |min(a, b)| (all 0 when there are no pairs).
    """
    a = np.asarray(a, dtype=float).ravel()
    b = np.asarray(b, dtype=float).ravel()
    if a.size == 0:
        return {"residual": 0.0, "max_abs_product": 0.0, "max_min": 0.0}
    prod = np.abs(a * b)
    scale = max(1.0, float(np.max(np.abs(a)))) * max(1.0, float(np.max(np.abs(b))))
    return {
        "residual": float(np.max(prod)) / scale,
        "max_abs_product": float(np.max(prod)),
        "max_min": float(np.max(np.abs(np.minimum(a, b)))),
    }


def pair_sides(pairs: list[Pair], index: dict[str, slice], y: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Stacked sides (a, b) of the pairs as expressions of a phase's algebraic vector y."""
    if not pairs:
        return ca.SX(0, 1), ca.SX(0, 1)
    sa, sb = [], []
    for p in pairs:
        ya = y[index[p.a].start + p.ia]
        yb = y[index[p.b].start + p.ib]
        da, db = p.sides(ya, yb)
        sa.append(da)
        sb.append(db)
    return ca.vertcat(*sa), ca.vertcat(*sb)
