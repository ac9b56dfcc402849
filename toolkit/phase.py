"""One phase of a problem: its grid, duration, dynamics, constraints, costs and pairs."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from toolkit.blocks import Block, as_column
from toolkit.complementarity import Pair, Side, lift_expression_pair, pairs_from_bounds
from toolkit.errors import ProblemError, ShapeError

SCHEMES = ("implicit_euler", "radau3")


class Declarations(Protocol):
    """What a phase reads of the problem it belongs to (a :class:`toolkit.problem.Problem`)."""

    blocks: dict[str, Block]

    def block_of(self, sym, kinds: tuple[str, ...]) -> Block:
        """The block a symbol or name stands for, of one of ``kinds``."""

    def check_expr(self, expr, what: str, allow_der: bool) -> ca.SX:
        """The expression as SX, checked to use only the problem's symbols."""

    def declare(self, name, kind, size, lb, ub, guess, phase) -> Block:
        """Declare a block of variables."""


@dataclass
class Phase:
    """One phase: its own grid, duration, dynamics, constraints, costs and complementarity.

    Create phases with :meth:`Problem.phase`; do not instantiate directly.

    Attributes:
        name: phase name.
        N: number of intervals of the grid.
        duration: fixed duration [s], or None when free.
        duration_bounds: (lo, hi) bounds [s] of a free duration.
        duration_guess: initial guess [s] of a free duration.
        scheme: "implicit_euler" or "radau3".
        T: SX symbol standing for the duration [s] (usable in any expression).
        duration_constant: name of the constant that sets the duration (changeable between
            solves without rebuilding, e.g. a shrinking MPC horizon), else None.
        continuous: whether the phase starts where the previous one ended (False: its first
            node is free or set by ``initial``, e.g. an independent experiment).
        initial: initial values per state block of a phase that is not continuous.
    """

    problem: Declarations
    name: str
    N: int
    duration: float | None
    duration_bounds: tuple[float, float]
    duration_guess: float
    scheme: str
    T: ca.SX
    duration_constant: str | None = None
    continuous: bool = True
    initial: dict = field(default_factory=dict)
    dae_rows: list = field(default_factory=list)
    equations: list = field(default_factory=list)
    constraints: list = field(default_factory=list)  # (expr, lb, ub)
    pairs: list = field(default_factory=list)
    costs: list = field(default_factory=list)
    local_blocks: list = field(default_factory=list)
    externals: list = field(default_factory=list)  # (Function, [SX args], lb, ub)

    def __repr__(self) -> str:
        """One line: name, grid, duration (fixed, free with bounds, or a constant), counts."""
        if self.duration_constant is not None:
            dur = f"duration = constant {self.duration_constant!r}"
        elif self.duration is None:
            lo, hi = self.duration_bounds
            dur = f"free duration in [{lo:g}, {hi:g}] s"
        else:
            dur = f"{self.duration:g} s"
        return (
            f"Phase({self.name!r}, N={self.N}, {dur}, {self.scheme}, "
            f"{len(self.dae_rows)} dynamics block(s), {len(self.constraints)} constraint(s), "
            f"{len(self.pairs)} complementarity pair(s))"
        )

    @property
    def free_duration(self) -> bool:
        """Whether the duration is a decision variable."""
        return self.duration is None

    def ode(self, state: str | ca.SX, rhs: ca.SX | float) -> None:
        """Add explicit dynamics ``d(state)/dt = rhs`` for one state block.

        Args:
            state: a state symbol returned by :meth:`Problem.state` (or its name).
            rhs: expression of the same size in x, y, u, p, constants, signals, t, T.
        """
        blk = self.problem.block_of(state, kinds=("state",))
        rhs = self.problem.check_expr(rhs, f"ode rhs of '{blk.name}'", allow_der=False)
        if rhs.numel() != blk.size:
            raise ShapeError(
                f"ode of '{blk.name}': rhs has {rhs.numel()} rows, state has {blk.size}"
            )
        self.dae_rows.append(blk.der - ca.reshape(rhs, -1, 1))

    def dae(self, residual: ca.SX) -> None:
        """Add implicit differential rows ``f(xdot, x, y, u, p) = 0``.

        The phase needs exactly nx differential rows in total (ode + dae).
        """
        self.dae_rows.append(self.problem.check_expr(residual, "dae residual", allow_der=True))

    def equation(self, expr: ca.SX) -> None:
        """Add algebraic equations ``g(x, y, u, p) = 0`` at every node."""
        self.equations.append(self.problem.check_expr(expr, "equation", allow_der=False))

    def path(self, expr: ca.SX) -> None:
        """Add path inequalities ``h(x, y, u, p) <= 0`` at every node."""
        self.constraint(expr, -np.inf, 0.0)

    def constraint(self, expr: ca.SX, lb: ArrayLike, ub: ArrayLike) -> None:
        """Add ``lb <= expr <= ub`` at every node (scalars broadcast)."""
        e = self.problem.check_expr(expr, "constraint", allow_der=False)
        n = e.numel()
        lo = as_column(lb, n, "constraint lb")
        hi = as_column(ub, n, "constraint ub")
        if np.any(lo > hi):
            raise ProblemError(f"constraint in phase '{self.name}': lb > ub")
        self.constraints.append((e, lo, hi))

    def external(self, fun: ca.Function, args, lb: ArrayLike, ub: ArrayLike) -> None:
        """Add ``lb <= fun(*args) <= ub`` at every interval end, for a casadi Function.

        For functions that cannot be written as SX expressions, such as the Coal signed
        distance (a casadi Callback with an exact Jacobian): ``args`` are SX expressions of
        the problem's variables; ``fun`` is evaluated on the NLP's MX graph, mapped over the
        grid (Radau phases: at the interval ends only). A problem with externals is solved
        without SX expansion.

        Args:
            fun: casadi Function with one input per arg and one column output.
            args: list of SX expressions matching fun's input sizes.
            lb: lower bounds (scalar or sequence of the output size).
            ub: upper bounds.
        """
        if not isinstance(fun, ca.Function):
            raise ProblemError(f"external: expected a casadi Function, got {type(fun).__name__}")
        args = list(args) if isinstance(args, (list, tuple)) else [args]
        if fun.n_in() != len(args) or fun.n_out() < 1:
            raise ShapeError(f"external '{fun.name()}': {fun.n_in()} inputs, {len(args)} args")
        checked = []
        for i, a in enumerate(args):
            e = self.problem.check_expr(a, f"external '{fun.name()}' arg {i}", allow_der=False)
            if e.numel() != fun.size1_in(i) * fun.size2_in(i):
                raise ShapeError(
                    f"external '{fun.name()}' arg {i}: {e.numel()} entries, "
                    f"function expects {fun.size1_in(i)}x{fun.size2_in(i)}"
                )
            checked.append(e)
        n = fun.size1_out(0) * fun.size2_out(0)
        lo, hi = as_column(lb, n, "external lb"), as_column(ub, n, "external ub")
        if np.any(lo > hi):
            raise ProblemError(f"external '{fun.name()}': lb > ub")
        self.externals.append((fun, checked, lo, hi))

    def running_cost(self, expr: ca.SX) -> None:
        """Add a running cost integrated over the phase, ``∫ expr dt``."""
        e = self.problem.check_expr(expr, "running cost", allow_der=False)
        if e.numel() != 1:
            raise ShapeError(f"running cost must be scalar, got {e.numel()} entries")
        self.costs.append(e)

    def algebraic(
        self, name: str, size: int = 1, lb: ArrayLike = -np.inf, ub: ArrayLike = np.inf,
        guess: ArrayLike | None = None,
    ) -> ca.SX:  # fmt: skip
        """Declare algebraic variables local to this phase (see :meth:`Problem.algebraic`)."""
        blk = self.problem.declare(name, "algebraic", size, lb, ub, guess, phase=self.name)
        self.local_blocks.append(blk)
        return blk.sym

    def complementarity(self, a: tuple[str, str] | ca.SX, b: tuple[str, str] | ca.SX) -> None:
        """Add complementarity pairs ``0 <= a ⊥ b >= 0`` (element-wise).

        Two forms:

        * bounded algebraic variables with the method's semantics (eq. 1c): ``a`` and ``b``
          are ``(name, "lower"|"upper")`` tuples; each side is measured from that bound,
          e.g. ``(("lam", "lower"), ("gap", "lower"))`` means
          ``0 <= lam - lam_lo ⊥ gap - gap_lo >= 0``.
          Both variables must have the named bound finite.
        * expressions: ``a`` and ``b`` are casadi expressions of equal size; they are lifted to
          phase-local slack variables ``s_a = a >= 0``, ``s_b = b >= 0``.
        """
        if isinstance(a, tuple) and isinstance(b, tuple):
            ba = self.problem.block_of(a[0], kinds=("algebraic",))
            bb = self.problem.block_of(b[0], kinds=("algebraic",))
            self._check_local(ba)
            self._check_local(bb)
            self.pairs.extend(pairs_from_bounds(ba, Side.parse(a[1]), bb, Side.parse(b[1])))
            return
        if isinstance(a, tuple) or isinstance(b, tuple):
            raise ProblemError("complementarity: give two (name, side) tuples or two expressions")
        ea = self.problem.check_expr(a, "complementarity a", allow_der=False)
        eb = self.problem.check_expr(b, "complementarity b", allow_der=False)
        if ea.numel() != eb.numel():
            raise ShapeError(f"complementarity: sides have {ea.numel()} and {eb.numel()} entries")
        k = sum(1 for blk in self.local_blocks if blk.name.startswith(f"_cs{self.name}_"))
        sa = self.algebraic(f"_cs{self.name}_{k}a", ea.numel(), lb=0.0, ub=np.inf)
        sb = self.algebraic(f"_cs{self.name}_{k}b", ea.numel(), lb=0.0, ub=np.inf)
        self.equation(sa - ca.reshape(ea, -1, 1))
        self.equation(sb - ca.reshape(eb, -1, 1))
        blk_a = self.problem.blocks[f"_cs{self.name}_{k}a"]
        blk_b = self.problem.blocks[f"_cs{self.name}_{k}b"]
        self.pairs.extend(lift_expression_pair(blk_a, blk_b))

    def _check_local(self, blk: Block) -> None:
        if blk.phase is not None and blk.phase != self.name:
            raise ProblemError(f"'{blk.name}' is local to phase '{blk.phase}', not '{self.name}'")

    def pair_list(self) -> list[Pair]:
        """Complementarity pairs of this phase (scalar pairs)."""
        return list(self.pairs)


def new_phase(
    problem: Declarations, name: str, N: int, duration, duration_guess: float | None, scheme: str
) -> Phase:
    """A new Phase of a problem (see :meth:`Problem.phase` for the arguments).

    Raises:
        ProblemError: a bad grid size, scheme, duration or duration guess.
    """
    if not isinstance(N, (int, np.integer)) or N < 1:
        raise ProblemError(f"phase '{name}': N must be a positive integer, got {N!r}")
    if scheme not in SCHEMES:
        raise ProblemError(f"phase '{name}': unknown scheme {scheme!r}; choose from {SCHEMES}")
    if isinstance(duration, (tuple, list)):
        if len(duration) != 2:
            raise ProblemError(f"phase '{name}': free duration needs (lo, hi)")
        lo, hi = float(duration[0]), float(duration[1])
        if not (0 < lo <= hi < np.inf):
            raise ProblemError(f"phase '{name}': duration bounds must satisfy 0 < lo <= hi < inf")
        guess = 0.5 * (lo + hi) if duration_guess is None else float(duration_guess)
        if not lo <= guess <= hi:
            raise ProblemError(f"phase '{name}': duration guess {guess} outside [{lo}, {hi}]")
        fixed = None
    elif isinstance(duration, (str, ca.SX)):
        blk = problem.block_of(duration, kinds=("constant",))
        if blk.size != 1:
            raise ProblemError(f"phase '{name}': duration constant '{blk.name}' must be scalar")
        fixed = float(blk.value[0])
        if not fixed > 0:
            raise ProblemError(f"phase '{name}': duration constant must be positive")
        lo = hi = guess = fixed
        ph = Phase(problem, name, int(N), fixed, (lo, hi), guess, scheme, ca.SX.sym(f"T_{name}"))
        ph.duration_constant = blk.name
        return ph
    else:
        fixed = float(duration)
        if not (np.isfinite(fixed) and fixed > 0):
            raise ProblemError(f"phase '{name}': duration must be positive, got {duration!r}")
        lo = hi = guess = fixed
    return Phase(problem, name, int(N), fixed, (lo, hi), guess, scheme, ca.SX.sym(f"T_{name}"))
