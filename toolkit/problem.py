"""Statement of a multi-phase optimal-control problem with complementarity, in continuous time."""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from toolkit.blocks import KINDS, Block, as_column, new_block
from toolkit.errors import ProblemError, ShapeError
from toolkit.phase import SCHEMES, Phase, new_phase

__all__ = ["KINDS", "SCHEMES", "Block", "Phase", "Problem", "as_column"]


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
        self.terminal_names: list[str | None] = []  # one per terminal constraint
        self.terminal_costs: list = []
        self.t = ca.SX.sym("t")
        self._der_syms: set = set()

    def __repr__(self) -> str:
        """One line: name, variable blocks per kind with sizes, phases, terminal rows."""
        kinds = []
        for kind, names in self.order.items():
            if names:
                body = ", ".join(f"{n}[{self.blocks[n].size}]" for n in names)
                kinds.append(f"{kind}s: {body}")
        phases = ", ".join(repr(ph) for ph in self.phases)
        return (
            f"Problem({self.name!r}; {'; '.join(kinds) or 'no variables'}; "
            f"phases: [{phases}]; {len(self.terminal_constraints)} terminal constraint(s))"
        )

    # ------------------------------------------------------------------ declarations
    def declare(
        self,
        name: str,
        kind: str,
        size: int,
        lb: ArrayLike = -np.inf,
        ub: ArrayLike = np.inf,
        guess: ArrayLike | None = None,
        phase: str | None = None,
    ) -> Block:
        """Declare a block of variables (used by the typed helpers below)."""
        if isinstance(name, str) and name in self.blocks:
            raise ProblemError(f"variable '{name}' declared twice")
        blk = new_block(name, kind, size, lb, ub, guess, phase)
        if kind == "state":
            self._der_syms.update(str(s) for s in ca.symvar(blk.der))
        self.blocks[name] = blk
        self.order[kind].append(name)
        return blk

    def state(
        self,
        name: str,
        size: int = 1,
        lb: ArrayLike = -np.inf,
        ub: ArrayLike = np.inf,
        initial: ArrayLike | None = None,
        guess: ArrayLike | None = None,
    ) -> ca.SX:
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

    def control(
        self, name: str, size: int = 1, lb: ArrayLike = -np.inf, ub: ArrayLike = np.inf,
        guess: ArrayLike | None = None,
    ) -> ca.SX:  # fmt: skip
        """Declare controls (piecewise constant, one value per interval)."""
        return self.declare(name, "control", size, lb, ub, guess).sym

    def algebraic(
        self, name: str, size: int = 1, lb: ArrayLike = -np.inf, ub: ArrayLike = np.inf,
        guess: ArrayLike | None = None,
    ) -> ca.SX:  # fmt: skip
        """Declare algebraic variables y, shared by all phases (one value per interval end)."""
        return self.declare(name, "algebraic", size, lb, ub, guess).sym

    def parameter(
        self, name: str, size: int = 1, lb: ArrayLike = -np.inf, ub: ArrayLike = np.inf,
        guess: ArrayLike | None = None,
    ) -> ca.SX:  # fmt: skip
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

    def constant(self, name: str, size: int = 1, value: ArrayLike = 0.0) -> ca.SX:
        """Declare constants: NLP parameters with a default value, overridable per solve."""
        blk = self.declare(name, "constant", size)
        blk.value = as_column(value, size, f"constant '{name}'")
        return blk.sym

    def signal(self, name: str, size: int = 1) -> ca.SX:
        """Declare a signal: per-node data (N+1 values per phase) given at solve time."""
        return self.declare(name, "signal", size).sym

    def der(self, state: str | ca.SX) -> ca.SX:
        """Symbol of the time derivative of a state block."""
        return self.block_of(state, kinds=("state",)).der

    def phase(
        self,
        name: str,
        N: int,
        duration: float | tuple[float, float] | str | ca.SX,
        duration_guess: float | None = None,
        scheme: str = "implicit_euler",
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
        ph = new_phase(self, name, N, duration, duration_guess, scheme)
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

    # ------------------------------------------------------------------ terminal
    def terminal(
        self, expr: ca.SX, lb: ArrayLike, ub: ArrayLike | None = None, name: str | None = None
    ) -> None:
        """Terminal constraint on the last node: ``lb <= expr <= ub`` (ub None: equality).

        Args:
            expr: expression of the final states, parameters and durations.
            lb: lower bound (scalar or one per row).
            ub: upper bound (None: ``lb``, an equality).
            name: names the constraint, so that :meth:`soften_terminal` can weigh its rows.
        """
        e = self.check_expr(expr, "terminal constraint", allow_der=False)
        n = e.numel()
        lo = as_column(lb, n, "terminal lb")
        hi = lo.copy() if ub is None else as_column(ub, n, "terminal ub")
        if name is not None and name in self.terminal_names:
            raise ProblemError(f"terminal constraint '{name}' declared twice")
        self.terminal_constraints.append((e, lo, hi))
        self.terminal_names.append(name)

    def final_state(self, state: str | ca.SX, value: ArrayLike) -> None:
        """Terminal equality ``state(tf) = value`` on a state block (named after the block)."""
        blk = self.block_of(state, kinds=("state",))
        name = blk.name if blk.name not in self.terminal_names else None
        self.terminal(
            blk.sym, as_column(value, blk.size, f"final value of '{blk.name}'"), name=name
        )

    def soften_terminal(self, weight: ArrayLike | dict[str, ArrayLike]) -> None:
        """Turn the terminal constraints into quadratic penalties (always-feasible problems).

        Each row ``lb <= e <= ub`` becomes the cost ``w·(max(0, lb − e)² + max(0, e − ub)²)``
        (``w·(e − lb)²`` for equalities; rows with both bounds infinite or weight 0 are
        dropped). Useful for receding-horizon re-plans from measured states, where a hard goal
        can be unreachable.

        Args:
            weight: scalar, one weight per terminal row (all terminal constraints stacked), or
                ``{name: weight(s)}`` of named constraints (scalar or one per row of that
                constraint; the rows of constraints not named get weight 0).

        Raises:
            ProblemError: negative weights, or a name no terminal constraint has.
        """
        if isinstance(weight, dict):
            unknown = sorted(set(weight) - {n for n in self.terminal_names if n is not None})
            if unknown:
                raise ProblemError(
                    f"soften_terminal: no terminal constraint named {unknown}; named: "
                    f"{[n for n in self.terminal_names if n is not None]}"
                )
            parts = [
                as_column(weight.get(name, 0.0), e.numel(), f"soften_terminal weight of {name}")
                for (e, _, _), name in zip(
                    self.terminal_constraints, self.terminal_names, strict=True
                )
            ]
            weight = np.concatenate(parts) if parts else np.zeros(0)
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
        self.terminal_names = []

    def terminal_cost(self, expr: ca.SX) -> None:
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

    def block_of(self, ref: str | ca.SX, kinds: Sequence[str] = KINDS) -> Block:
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

    def check_expr(self, expr: object, what: str, allow_der: bool) -> ca.SX:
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
