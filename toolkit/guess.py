"""Initial points of the NLP: from declared guesses, from a dict of trajectories, from a plan."""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from toolkit.errors import ProblemError
from toolkit.layout import Transcribed, broadcast
from toolkit.plan import Plan

if TYPE_CHECKING:
    from toolkit.problem import Problem


def default_guess(tr: Transcribed) -> np.ndarray:
    """Decision vector from the declared guesses, bounds, initial and final values.

    States without a guess go linearly from their initial value to their final value (a
    terminal equality on the whole block) over the whole horizon; other variables take 0
    clipped into their bounds; free durations their declared guess.
    """
    pr, lay = tr.problem, tr.layout
    w = np.zeros(lay.size)
    total = sum(ph.N for ph in pr.phases)
    finals = _final_values(pr)
    k0 = 0
    for ph in pr.phases:
        frac = (k0 + np.arange(ph.N + 1)) / total
        for n in pr.names("state"):
            blk = pr.blocks[n]
            if blk.guess is not None:
                vals = _resample(blk.guess, frac, blk.size, n)
            else:
                start = blk.initial if blk.initial is not None else np.full(blk.size, np.nan)
                if not ph.continuous and n in ph.initial:
                    start = ph.initial[n]
                mid = _default_value(blk.lb, blk.ub)
                start = np.where(np.isnan(start), mid, start)
                end = finals.get(n, start)
                vals = start[None] + frac[:, None] * (end - start)[None]
            lay.set(w, n, np.clip(vals, blk.lb, blk.ub), ph.name)
        for n in pr.names("control") + pr.names("algebraic", ph):
            blk = pr.blocks[n]
            if blk.guess is not None:
                vals = _resample(blk.guess, frac[1:], blk.size, n)
            else:
                vals = _default_value(blk.lb, blk.ub)
            lay.set(w, n, np.clip(vals, blk.lb, blk.ub), ph.name)
        k0 += ph.N
    for n in pr.names("parameter"):
        blk = pr.blocks[n]
        lay.set(w, n, np.clip(blk.guess, blk.lb, blk.ub), pr.phases[0].name)
    seg = lay.segment("", "T")
    for i, name in enumerate(lay.free_T):
        ph = next(p for p in pr.phases if p.name == name)
        w[seg.offset + i] = ph.duration_guess
    return w


def _final_values(pr: Problem) -> dict[str, np.ndarray]:
    """Final values of the state blocks fixed whole by a terminal equality."""
    finals = {}
    for expr, lo, hi in pr.terminal_constraints:
        for n in pr.names("state"):
            sym = pr.blocks[n].sym
            if expr.shape == sym.shape and ca.is_equal(expr, sym) and np.allclose(lo, hi):
                finals[n] = lo
    return finals


def _default_value(lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """0 clipped into the bounds."""
    return np.clip(np.zeros_like(lb), lb, ub)


def _resample(guess, frac: np.ndarray, n: int, name: str) -> np.ndarray:
    """Sample a guess at fractions ``frac`` of the whole horizon.

    A (K, n) trajectory is spread over the horizon and interpolated; a constant is broadcast.
    """
    arr = np.asarray(guess, dtype=float)
    if arr.ndim == 2 and arr.shape[0] > 1:
        src = np.linspace(0, 1, arr.shape[0])
        return np.column_stack([np.interp(frac, src, arr[:, j]) for j in range(n)])
    return broadcast(arr, len(frac), n, name)


def initial_point(
    tr: Transcribed,
    signature: str,
    guess: Plan | dict | np.ndarray | None,
    duals: tuple | None = None,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Initial point ``(w0, lam_x, lam_g)`` from a guess (see :meth:`Solver.solve`).

    A plan of the same NLP (same ``signature``) gives its vectors and multipliers; a plan of
    another structure or a dict gives trajectories written over the default guess; a vector
    is taken as is. Without multipliers from the guess, ``duals`` (lam_x, lam_g) of the same
    NLP give them (ignored when their sizes are another NLP's).

    Raises:
        ProblemError: a guess vector of the wrong size or with NaN or inf.
    """
    w0, lam_x, lam_g = _point(tr, signature, guess)
    if duals is not None and lam_x is None:
        lx, lg = (np.asarray(d, dtype=float).ravel() for d in duals)
        if lx.size == tr.layout.size and lg.size == tr.lbg.size:
            lam_x, lam_g = lx, lg
    return w0, lam_x, lam_g


def _point(tr: Transcribed, signature: str, guess) -> tuple:
    if guess is None:
        return default_guess(tr), None, None
    if isinstance(guess, Plan):
        if guess.signature == signature and guess.w is not None:
            return np.array(guess.w, dtype=float), guess.lam_x, guess.lam_g
        return guess_from_dict(tr, plan_to_dict(guess)), None, None
    if isinstance(guess, dict):
        return guess_from_dict(tr, guess), None, None
    arr = np.asarray(guess, dtype=float)
    if arr.shape != (tr.layout.size,):
        raise ProblemError(f"guess vector: expected ({tr.layout.size},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ProblemError("guess vector contains NaN or inf")
    return arr.copy(), None, None


def guess_from_dict(tr: Transcribed, guess: dict) -> np.ndarray:
    """Decision vector from ``{name: value or (K, n) trajectory}`` over the default guess.

    A trajectory of a block present in several phases is spread over all of them; per-phase
    values go under ``"phases": {phase: {name: ...}}`` and durations under
    ``"durations": {phase: T}``.
    """
    lay = tr.layout
    w = default_guess(tr)
    for name, val in guess.items():
        if name in ("phases", "durations"):
            continue
        kind = lay.kind_of(name)
        if kind == "parameter":
            lay.set(w, name, val, lay.phases[0])
            continue
        phases = [p for p in lay.phases if lay.has(name, p)]
        arr = np.asarray(val, dtype=float)
        if arr.ndim == 2 and arr.shape[0] > 1 and len(phases) > 1:
            _spread(w, lay, name, kind, arr, phases)
        else:
            for p in phases:
                lay.set(w, name, arr, p)
    for p, vals in guess.get("phases", {}).items():
        for name, val in vals.items():
            lay.set(w, name, val, p)
    seg = lay.segment("", "T")
    for i, p in enumerate(lay.free_T):
        if p in guess.get("durations", {}):
            w[seg.offset + i] = float(guess["durations"][p])
    return w


def _spread(w, lay, name: str, kind: str, arr: np.ndarray, phases: list[str]) -> None:
    """Write one (K, n) trajectory over several phases, resampled by grid index."""
    tot = sum(lay.grid[p] for p in phases)
    k = 0
    src = np.linspace(0, 1, arr.shape[0])
    for p in phases:
        npts = lay.grid[p] + 1 if kind == "state" else lay.grid[p]
        off = 0 if kind == "state" else 1
        frac = (k + off + np.arange(npts)) / tot
        vals = np.column_stack([np.interp(frac, src, arr[:, j]) for j in range(arr.shape[1])])
        lay.set(w, name, vals, p)
        k += lay.grid[p]


def plan_to_dict(plan: Plan) -> dict:
    """Guess dict from a plan of another structure (trajectories resampled)."""
    out = {}
    for name, kind in plan.kinds.items():
        if name.startswith("_"):
            continue
        getter = {"state": plan.x, "control": plan.u, "algebraic": plan.y}[kind]
        try:
            out[name] = getter(name)
        except ProblemError:
            continue
    for key in plan.arrays:
        if key.startswith("p/"):
            out[key[2:]] = plan.arrays[key]
    return out
