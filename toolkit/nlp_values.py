"""Numeric vectors of a transcribed NLP: variable bounds, initial state, parameters, durations."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from toolkit.blocks import as_column
from toolkit.errors import ProblemError
from toolkit.layout import Transcribed

if TYPE_CHECKING:
    from toolkit.problem import Problem


def variable_bounds(tr: Transcribed, initial: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Variable bounds lbx, ubx, with the initial state fixed (overrides by state name)."""
    pr, lay = tr.problem, tr.layout
    lbx, ubx = np.full(lay.size, -np.inf), np.full(lay.size, np.inf)
    for ph in pr.phases:
        for kind, role in (("state", "X"), ("control", "U")):
            seg = lay.segment(ph.name, role)
            lo, hi = pr.bounds(kind)
            seg.write(lbx, np.tile(lo[:, None], seg.cols))
            seg.write(ubx, np.tile(hi[:, None], seg.cols))
            if role == "X" and ph.scheme == "radau3":
                xc = lay.segment(ph.name, "Xc")
                xc.write(lbx, np.tile(lo[:, None], xc.cols))
                xc.write(ubx, np.tile(hi[:, None], xc.cols))
        seg = lay.segment(ph.name, "Y")
        lo, hi = pr.bounds("algebraic", ph)
        seg.write(lbx, np.tile(lo[:, None], seg.cols))
        seg.write(ubx, np.tile(hi[:, None], seg.cols))
    seg = lay.segment("", "P")
    for n in pr.names("parameter"):
        r = lay.rows["parameter"][n]
        lbx[seg.offset + r.start : seg.offset + r.stop] = pr.blocks[n].lb
        ubx[seg.offset + r.start : seg.offset + r.stop] = pr.blocks[n].ub
    seg = lay.segment("", "T")
    for i, name in enumerate(lay.free_T):
        ph = next(p for p in pr.phases if p.name == name)
        lbx[seg.offset + i], ubx[seg.offset + i] = ph.duration_bounds
    _fix_initial_values(tr, lbx, ubx, initial)
    return lbx, ubx


def _fix_initial_values(tr: Transcribed, lbx, ubx, initial: dict | None) -> None:
    """Fix the first node (and the first node of every restarting phase) in the bounds."""
    pr, lay = tr.problem, tr.layout
    for ph in pr.phases[1:]:
        if ph.continuous:
            continue
        seg = lay.segment(ph.name, "X")
        for n, val in ph.initial.items():
            r = lay.rows["state"][n]
            idx = seg.offset + np.arange(r.start, r.stop)
            fixed = np.isfinite(val)
            lbx[idx[fixed]] = val[fixed]
            ubx[idx[fixed]] = val[fixed]
    first = lay.segment(pr.phases[0].name, "X")
    x0 = initial_state(pr, initial)
    free = np.isnan(x0)
    rows = slice(first.offset, first.offset + tr.nx)
    lbx[rows] = np.where(free, lbx[rows], x0)
    ubx[rows] = np.where(free, ubx[rows], x0)


def initial_state(pr: Problem, initial: dict | None = None) -> np.ndarray:
    """Stacked initial state (NaN where free), with per-block overrides.

    Raises:
        ProblemError: values for a state that does not exist.
    """
    initial = dict(initial or {})
    parts = []
    for n in pr.names("state"):
        blk = pr.blocks[n]
        if n in initial:
            parts.append(as_column(initial.pop(n), blk.size, f"initial '{n}'", allow_nan=True))
        else:
            parts.append(blk.initial if blk.initial is not None else np.full(blk.size, np.nan))
    if initial:
        raise ProblemError(f"initial values given for unknown states {sorted(initial)}")
    return np.concatenate(parts) if parts else np.zeros(0)


def parameter_vector(
    tr: Transcribed,
    constants: dict | None = None,
    signals: dict | None = None,
    penalty: float = 0.0,
) -> np.ndarray:
    """The NLP parameter vector from constants (defaults overridden), signals and the penalty.

    Raises:
        ProblemError: unknown or missing names, wrong shapes, NaN or inf.
    """
    pv = np.zeros(tr.n_p)
    pv[tr.p_index["c"]] = _constant_values(tr.problem, constants)
    _write_signals(tr, pv, signals)
    pv[tr.p_index["penalty"]] = penalty
    return pv


def _constant_values(pr: Problem, constants: dict | None) -> np.ndarray:
    constants = dict(constants or {})
    out = []
    for n in pr.names("constant"):
        blk = pr.blocks[n]
        val = constants.pop(n, blk.value)
        arr = np.asarray(val, dtype=float).reshape(-1)
        if arr.size == 1:
            arr = np.full(blk.size, arr[0])
        if arr.size != blk.size or not np.all(np.isfinite(arr)):
            raise ProblemError(f"constant '{n}': need {blk.size} finite values")
        out.append(arr)
    if constants:
        raise ProblemError(f"values given for unknown constants {sorted(constants)}")
    return np.concatenate(out) if out else np.zeros(0)


def _write_signals(tr: Transcribed, pv: np.ndarray, signals: dict | None) -> None:
    pr = tr.problem
    signals = dict(signals or {})
    names = pr.names("signal")
    missing = [n for n in names if n not in signals]
    if missing:
        raise ProblemError(f"no values given for signals {missing}")
    extra = set(signals) - set(names)
    if extra:
        raise ProblemError(f"values given for unknown signals {sorted(extra)}")
    for ph in pr.phases:
        mat = np.zeros((tr.ns, ph.N + 1))
        r = 0
        for n in names:
            size = pr.blocks[n].size
            mat[r : r + size] = _signal_values(signals[n], n, size, ph, len(pr.phases)).T
            r += size
        pv[tr.sig_slices[ph.name]] = mat.T.reshape(-1)


def _signal_values(val, name: str, size: int, ph, n_phases: int) -> np.ndarray:
    """The (N+1, size) values of one signal in one phase, checked."""
    if isinstance(val, dict):
        if ph.name not in val:
            raise ProblemError(f"signal '{name}': no values for phase '{ph.name}'")
        val = val[ph.name]
    elif n_phases > 1:
        raise ProblemError(f"signal '{name}': give a dict phase -> (N+1, n) array")
    arr = np.asarray(val, dtype=float)
    if arr.ndim == 1 and size == 1:
        arr = arr[:, None]
    if arr.shape != (ph.N + 1, size):
        raise ProblemError(
            f"signal '{name}' in phase '{ph.name}': expected shape "
            f"({ph.N + 1}, {size}), got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ProblemError(f"signal '{name}': contains NaN or inf")
    return arr


def constant_row(pr: Problem, name: str) -> int:
    """Row of a scalar constant in the stacked constant vector.

    Raises:
        ProblemError: no constant of that name.
    """
    k = 0
    for n in pr.names("constant"):
        if n == name:
            return k
        k += pr.blocks[n].size
    raise ProblemError(f"unknown constant '{name}'")


def durations(tr: Transcribed, w: np.ndarray, pv: np.ndarray | None = None) -> dict:
    """Phase durations [s] at a decision vector (and NLP parameters for constant ones)."""
    seg = tr.layout.segment("", "T")
    out = {}
    i = 0
    for ph in tr.problem.phases:
        if ph.free_duration:
            out[ph.name] = float(w[seg.offset + i])
            i += 1
        elif ph.duration_constant is not None and pv is not None:
            out[ph.name] = float(pv[constant_row(tr.problem, ph.duration_constant)])
        else:
            out[ph.name] = float(ph.duration)
    return out
