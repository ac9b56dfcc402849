"""Statement of a multi-phase optimal-control problem with complementarity, in continuous time."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from toolkit.complementarity import Pair, Side, lift_expression_pair, pairs_from_bounds
from toolkit.errors import ProblemError, ShapeError

KINDS = ("state", "control", "algebraic", "parameter", "constant", "signal")
SCHEMES = ("implicit_euler", "radau3")


def as_column(value, n: int, what: str, allow_nan: bool = False) -> np.ndarray:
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

    problem: Problem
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

    @property
    def free_duration(self) -> bool:
        """Whether the duration is a decision variable."""
        return self.duration is None

    def ode(self, state, rhs) -> None:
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

    def dae(self, residual) -> None:
        """Add implicit differential rows ``f(xdot, x, y, u, p) = 0``.

        The phase needs exactly nx differential rows in total (ode + dae).
        """
        self.dae_rows.append(self.problem.check_expr(residual, "dae residual", allow_der=True))

    def equation(self, expr) -> None:
        """Add algebraic equations ``g(x, y, u, p) = 0`` at every node."""
        self.equations.append(self.problem.check_expr(expr, "equation", allow_der=False))

    def path(self, expr) -> None:
        """Add path inequalities ``h(x, y, u, p) <= 0`` at every node."""
        self.constraint(expr, -np.inf, 0.0)

    def constraint(self, expr, lb, ub) -> None:
        """Add ``lb <= expr <= ub`` at every node (scalars broadcast)."""
        e = self.problem.check_expr(expr, "constraint", allow_der=False)
        n = e.numel()
        lo = as_column(lb, n, "constraint lb")
        hi = as_column(ub, n, "constraint ub")
        if np.any(lo > hi):
            raise ProblemError(f"constraint in phase '{self.name}': lb > ub")
        self.constraints.append((e, lo, hi))

    def external(self, fun: ca.Function, args, lb, ub) -> None:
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

    def running_cost(self, expr) -> None:
        """Add a running cost integrated over the phase, ``∫ expr dt``."""
        e = self.problem.check_expr(expr, "running cost", allow_der=False)
        if e.numel() != 1:
            raise ShapeError(f"running cost must be scalar, got {e.numel()} entries")
        self.costs.append(e)

    def algebraic(self, name: str, size: int = 1, lb=-np.inf, ub=np.inf, guess=None) -> ca.SX:
        """Declare algebraic variables local to this phase (see :meth:`Problem.algebraic`)."""
        blk = self.problem.declare(name, "algebraic", size, lb, ub, guess, phase=self.name)
        self.local_blocks.append(blk)
        return blk.sym

    def complementarity(self, a, b) -> None:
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


class Problem:
    """A multi-phase optimal-control problem (DAE + complementarity), no discretisation inside.

    Variables are declared on the problem: states x (continuous across phases), controls u,
    algebraic variables y, time-invariant parameters p (decision variables), constants (NLP
    parameters that can change between solves without rebuilding, e.g. a goal) and signals
    (per-node data, e.g. measurements). Each phase adds its own dynamics and constraints.

    Example:
        >>> prob = Problem("double_integrator")
        >>> x = prob.state("x", 1, initial=0.0)
        >>> v = prob.state("v", 1, initial=0.0)
        >>> u = prob.control("u", 1, lb=-1, ub=1)
        >>> ph = prob.phase("move", N=50, duration=2.0)
        >>> ph.ode(x, v); ph.ode(v, u); ph.running_cost(u**2)
        >>> prob.final_state(x, 1.0); prob.final_state(v, 0.0)
    """

    def __init__(self, name: str = "problem"):
        self.name = name
        self.blocks: dict[str, Block] = {}
        self.order: dict[str, list[str]] = {k: [] for k in KINDS}
        self.phases: list[Phase] = []
        self.terminal_constraints: list = []  # (expr, lb, ub)
        self.terminal_costs: list = []
        self.t = ca.SX.sym("t")
        self._der_syms: set = set()

    # ------------------------------------------------------------------ declarations
    def declare(self, name, kind, size, lb=-np.inf, ub=np.inf, guess=None, phase=None) -> Block:
        """Declare a block of variables (used by the typed helpers below)."""
        if not isinstance(name, str) or not name.isidentifier():
            raise ProblemError(f"variable name {name!r} must be a Python identifier")
        if name in self.blocks:
            raise ProblemError(f"variable '{name}' declared twice")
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
            self._der_syms.update(str(s) for s in ca.symvar(blk.der))
        self.blocks[name] = blk
        self.order[kind].append(name)
        return blk

    def state(self, name, size=1, lb=-np.inf, ub=np.inf, initial=None, guess=None) -> ca.SX:
        """Declare differential states.

        Args:
            name: block name.
            size: number of entries.
            lb: lower bounds (scalar or sequence).
            ub: upper bounds.
            initial: initial values x(t0) (scalar/sequence; NaN entries free; None all free).
            guess: initial guess (scalar, (size,) or a (K, size) trajectory resampled per phase).

        Returns:
            The SX symbol of the block; ``problem.der(sym)`` is its time derivative.
        """
        blk = self.declare(name, "state", size, lb, ub, guess)
        if initial is not None:
            blk.initial = as_column(initial, blk.size, f"'{name}' initial", allow_nan=True)
        return blk.sym

    def control(self, name, size=1, lb=-np.inf, ub=np.inf, guess=None) -> ca.SX:
        """Declare controls (piecewise constant, one value per interval)."""
        return self.declare(name, "control", size, lb, ub, guess).sym

    def algebraic(self, name, size=1, lb=-np.inf, ub=np.inf, guess=None) -> ca.SX:
        """Declare algebraic variables y, shared by all phases (one value per interval end)."""
        return self.declare(name, "algebraic", size, lb, ub, guess).sym

    def parameter(self, name, size=1, lb=-np.inf, ub=np.inf, guess=None) -> ca.SX:
        """Declare time-invariant parameters p (decision variables; lb == ub fixes them)."""
        blk = self.declare(name, "parameter", size, lb, ub, guess)
        if guess is None:
            lo, hi = blk.lb, blk.ub
            blk.guess = np.where(
                np.isfinite(lo) & np.isfinite(hi),
                0.5 * (lo + hi),
                np.clip(0.0, lo, hi),
            )
        return blk.sym

    def constant(self, name, size=1, value=0.0) -> ca.SX:
        """Declare constants: NLP parameters with a default value, overridable per solve."""
        blk = self.declare(name, "constant", size)
        blk.value = as_column(value, size, f"constant '{name}'")
        return blk.sym

    def signal(self, name, size=1) -> ca.SX:
        """Declare a signal: per-node data (N+1 values per phase) given at solve time."""
        return self.declare(name, "signal", size).sym

    def der(self, state) -> ca.SX:
        """Symbol of the time derivative of a state block."""
        return self.block_of(state, kinds=("state",)).der

    def phase(
        self,
        name,
        N,
        duration,
        duration_guess=None,
        scheme="implicit_euler",
        continuous: bool = True,
        initial: dict | None = None,
    ) -> Phase:
        """Add a phase.

        Args:
            name: phase name.
            N: number of grid intervals (>= 1).
            duration: fixed duration [s] (float); (lo, hi) bounds [s] for a free duration; or
                a scalar constant (its name or symbol, see :meth:`constant`) whose value sets
                the duration at each solve.
            duration_guess: initial guess of a free duration [s] (default: midpoint).
            scheme: "implicit_euler" (any phase) or "radau3" (phases without complementarity).
            continuous: start where the previous phase ended (default). With False the phase
                restarts: its first node is its own, free or fixed by ``initial`` (several
                experiments sharing parameters, each with its own initial state and length).
            initial: ``{state name: values}`` for a phase that is not continuous (NaN: free).

        Returns:
            The new Phase.
        """
        if any(p.name == name for p in self.phases):
            raise ProblemError(f"phase '{name}' declared twice")
        ph = self._new_phase(name, N, duration, duration_guess, scheme)
        ph.continuous = bool(continuous)
        if initial:
            if ph.continuous:
                raise ProblemError(f"phase '{name}': initial values need continuous=False")
            for key, val in initial.items():
                blk = self.block_of(key, kinds=("state",))
                ph.initial[blk.name] = as_column(
                    val, blk.size, f"phase '{name}' initial '{key}'", allow_nan=True
                )
        self.phases.append(ph)
        return ph

    def _new_phase(self, name, N, duration, duration_guess, scheme) -> Phase:
        if not isinstance(N, (int, np.integer)) or N < 1:
            raise ProblemError(f"phase '{name}': N must be a positive integer, got {N!r}")
        if scheme not in SCHEMES:
            raise ProblemError(f"phase '{name}': unknown scheme {scheme!r}; choose from {SCHEMES}")
        if isinstance(duration, (tuple, list)):
            if len(duration) != 2:
                raise ProblemError(f"phase '{name}': free duration needs (lo, hi)")
            lo, hi = float(duration[0]), float(duration[1])
            if not (0 < lo <= hi < np.inf):
                raise ProblemError(
                    f"phase '{name}': duration bounds must satisfy 0 < lo <= hi < inf"
                )
            guess = 0.5 * (lo + hi) if duration_guess is None else float(duration_guess)
            if not lo <= guess <= hi:
                raise ProblemError(f"phase '{name}': duration guess {guess} outside [{lo}, {hi}]")
            fixed = None
        elif isinstance(duration, (str, ca.SX)):
            blk = self.block_of(duration, kinds=("constant",))
            if blk.size != 1:
                raise ProblemError(f"phase '{name}': duration constant '{blk.name}' must be scalar")
            fixed = float(blk.value[0])
            if not fixed > 0:
                raise ProblemError(f"phase '{name}': duration constant must be positive")
            lo = hi = guess = fixed
            ph = Phase(self, name, int(N), fixed, (lo, hi), guess, scheme, ca.SX.sym(f"T_{name}"))
            ph.duration_constant = blk.name
            return ph
        else:
            fixed = float(duration)
            if not (np.isfinite(fixed) and fixed > 0):
                raise ProblemError(f"phase '{name}': duration must be positive, got {duration!r}")
            lo = hi = guess = fixed
        return Phase(self, name, int(N), fixed, (lo, hi), guess, scheme, ca.SX.sym(f"T_{name}"))

    # ------------------------------------------------------------------ terminal
    def terminal(self, expr, lb, ub=None) -> None:
        """Terminal constraint on the last node: ``lb <= expr <= ub`` (ub None: equality)."""
        e = self.check_expr(expr, "terminal constraint", allow_der=False)
        n = e.numel()
        lo = as_column(lb, n, "terminal lb")
        hi = lo.copy() if ub is None else as_column(ub, n, "terminal ub")
        self.terminal_constraints.append((e, lo, hi))

    def final_state(self, state, value) -> None:
        """Terminal equality ``state(tf) = value`` on a state block."""
        blk = self.block_of(state, kinds=("state",))
        self.terminal(blk.sym, as_column(value, blk.size, f"final value of '{blk.name}'"))

    def soften_terminal(self, weight) -> None:
        """Turn the terminal constraints into quadratic penalties (always-feasible problems).

        Each row ``lb <= e <= ub`` becomes the cost ``w·(max(0, lb − e)² + max(0, e − ub)²)``
        (``w·(e − lb)²`` for equalities; rows with both bounds infinite are dropped). Useful for
        receding-horizon re-plans from measured states, where a hard goal can be unreachable.

        Args:
            weight: scalar, or one weight per terminal row (all terminal constraints stacked).
        """
        rows = sum(e.numel() for e, _, _ in self.terminal_constraints)
        w = as_column(weight, rows, "soften_terminal weight")
        if np.any(w < 0):
            raise ProblemError("soften_terminal: weights must be non-negative")
        k = 0
        for e, lo, hi in self.terminal_constraints:
            for i in range(e.numel()):
                if lo[i] == hi[i]:
                    pen = (e[i] - lo[i]) ** 2
                else:
                    pen = 0
                    if np.isfinite(lo[i]):
                        pen += ca.fmax(0, lo[i] - e[i]) ** 2
                    if np.isfinite(hi[i]):
                        pen += ca.fmax(0, e[i] - hi[i]) ** 2
                if not isinstance(pen, int):
                    self.terminal_costs.append(w[k] * pen)
                k += 1
        self.terminal_constraints = []

    def terminal_cost(self, expr) -> None:
        """Add a terminal cost φ(x(tf), p, T...)."""
        e = self.check_expr(expr, "terminal cost", allow_der=False)
        if e.numel() != 1:
            raise ShapeError("terminal cost must be scalar")
        self.terminal_costs.append(e)

    # ------------------------------------------------------------------ queries
    def vector(self, kind: str, phase: Phase | None = None) -> ca.SX:
        """Stacked symbol of all blocks of one kind (algebraic: global + phase-local)."""
        names = [n for n in self.order[kind] if self.blocks[n].phase is None]
        if kind == "algebraic" and phase is not None:
            names += [b.name for b in phase.local_blocks]
        if not names:
            return ca.SX(0, 1)
        return ca.vertcat(*[self.blocks[n].sym for n in names])

    def names(self, kind: str, phase: Phase | None = None) -> list[str]:
        """Block names of one kind, in stacking order."""
        names = [n for n in self.order[kind] if self.blocks[n].phase is None]
        if kind == "algebraic" and phase is not None:
            names += [b.name for b in phase.local_blocks]
        return names

    def bounds(self, kind: str, phase: Phase | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Stacked lower and upper bounds of all blocks of one kind (see :meth:`vector`)."""
        names = self.names(kind, phase)
        lo = [self.blocks[n].lb for n in names] or [np.zeros(0)]
        hi = [self.blocks[n].ub for n in names] or [np.zeros(0)]
        return np.concatenate(lo), np.concatenate(hi)

    def size(self, kind: str, phase: Phase | None = None) -> int:
        """Total size of one kind."""
        return sum(self.blocks[n].size for n in self.names(kind, phase))

    def xdot(self) -> ca.SX:
        """Stacked derivative symbols of all states."""
        ders = [self.blocks[n].der for n in self.order["state"]]
        return ca.vertcat(*ders) if ders else ca.SX(0, 1)

    def block_of(self, ref, kinds: Sequence[str] = KINDS) -> Block:
        """Find a block by name or by its symbol."""
        if isinstance(ref, str):
            blk = self.blocks.get(ref)
        else:
            try:
                sym = ca.SX(ref)
            except (NotImplementedError, TypeError, RuntimeError):
                raise ProblemError(f"expected a variable name or symbol, got {ref!r}") from None
            blk = next(
                (
                    b
                    for b in self.blocks.values()
                    if b.sym.shape == sym.shape and ca.is_equal(b.sym, sym)
                ),
                None,
            )
        if blk is None:
            known = ", ".join(self.blocks) or "none"
            raise ProblemError(f"unknown variable {ref!s}; declared: {known}")
        if blk.kind not in kinds:
            raise ProblemError(f"'{blk.name}' is a {blk.kind}, expected one of {tuple(kinds)}")
        return blk

    def check_expr(self, expr, what: str, allow_der: bool) -> ca.SX:
        """Check an expression uses only declared symbols; return it as an SX column."""
        try:
            e = ca.SX(expr) if not isinstance(expr, ca.SX) else expr
        except Exception as exc:  # casadi raises NotImplementedError/TypeError on MX etc.
            raise ProblemError(
                f"{what}: not a casadi SX expression ({type(expr).__name__})"
            ) from exc
        e = ca.reshape(e, -1, 1)
        known = {str(s) for b in self.blocks.values() for s in ca.symvar(b.sym)}
        known |= {str(s) for ph in self.phases for s in ca.symvar(ph.T)}
        known.add("t")
        used = {str(s) for s in ca.symvar(e)}
        if allow_der:
            known |= self._der_syms
        elif used & self._der_syms:
            raise ProblemError(f"{what}: state derivatives may appear only in dae() residuals")
        unknown = used - known
        if unknown:
            raise ProblemError(f"{what}: uses undeclared symbols {sorted(unknown)}")
        return e

    def validate(self) -> None:
        """Check the statement is complete and consistent; raise ProblemError if not."""
        if not self.phases:
            raise ProblemError(f"problem '{self.name}' has no phase")
        nx = self.size("state")
        for ph in self.phases:
            rows = sum(r.numel() for r in ph.dae_rows)
            if rows != nx:
                raise ProblemError(
                    f"phase '{ph.name}': {rows} differential rows (ode + dae) for {nx} states"
                )
            if ph.scheme == "radau3" and ph.pairs:
                raise ProblemError(
                    f"phase '{ph.name}': complementarity needs scheme 'implicit_euler' (radau3 "
                    "is for smooth phases)"
                )
