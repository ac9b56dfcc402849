"""Where every named trajectory lives in the NLP decision vector, and how to read/write it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from toolkit.errors import ProblemError, ShapeError

if TYPE_CHECKING:
    from toolkit.problem import Problem

_S6 = np.sqrt(6.0)
RADAU_TAU = np.array([0.0, (4 - _S6) / 10, (4 + _S6) / 10, 1.0])
"""Radau IIA (3 points) collocation times in an interval [0, 1], with the start point 0."""


@dataclass(frozen=True)
class Segment:
    """A matrix stored column-major in the decision vector.

    Attributes:
        key: (phase name or "", role) with role in {"X", "Xc", "Y", "U", "P", "T"}.
        offset: first index in the decision vector.
        rows: number of rows (the stacked size of the kind).
        cols: number of columns (grid points).
    """

    key: tuple[str, str]
    offset: int
    rows: int
    cols: int

    @property
    def stop(self) -> int:
        """One past the last index."""
        return self.offset + self.rows * self.cols

    def read(self, w: np.ndarray) -> np.ndarray:
        """The (rows, cols) matrix from a decision vector."""
        return np.asarray(w[self.offset : self.stop]).reshape(self.cols, self.rows).T

    def write(self, w: np.ndarray, mat: np.ndarray) -> None:
        """Write a (rows, cols) matrix into a decision vector in place."""
        w[self.offset : self.stop] = np.asarray(mat, dtype=float).T.reshape(-1)


@dataclass
class Layout:
    """Map from (phase, role) to segments, and from block names to row ranges.

    Roles: "X" states at nodes (phase 0 owns N+1 columns, later phases N: their first node is the
    previous phase's last), "Xc" inner Radau collocation states (2 per interval), "Y" algebraic
    (1 per interval with implicit Euler, 3 with Radau), "U" controls (1 per interval), "P"
    parameters, "T" free phase durations.
    """

    segments: dict[tuple[str, str], Segment] = field(default_factory=dict)
    rows: dict[str, dict[str, slice]] = field(default_factory=dict)  # kind/phase -> name -> rows
    phases: list[str] = field(default_factory=list)
    grid: dict[str, int] = field(default_factory=dict)
    schemes: dict[str, str] = field(default_factory=dict)
    free_T: list[str] = field(default_factory=list)
    restarts: set = field(default_factory=set)  # phases whose first node is their own
    size: int = 0

    def add(self, phase: str, role: str, rows: int, cols: int) -> Segment:
        """Append a segment at the end of the decision vector."""
        seg = Segment((phase, role), self.size, rows, cols)
        self.segments[(phase, role)] = seg
        self.size = seg.stop
        return seg

    def segment(self, phase: str, role: str) -> Segment:
        """Segment of a phase and role."""
        return self.segments[(phase, role)]

    def _rows(self, name: str, phase: str) -> tuple[str, slice]:
        for role_kind in ("state", "control", "parameter"):
            if name in self.rows[role_kind]:
                return role_kind, self.rows[role_kind][name]
        alg = self.rows.get(f"algebraic:{phase}", {})
        if name in alg:
            return "algebraic", alg[name]
        known = sorted(
            set(self.rows["state"])
            | set(self.rows["control"])
            | set(self.rows["parameter"])
            | {n for k, v in self.rows.items() if k.startswith("algebraic:") for n in v}
        )
        raise ProblemError(f"no trajectory named '{name}' in phase '{phase}'; known: {known}")

    def state_nodes(self, w: np.ndarray, phase: str) -> np.ndarray:
        """All N+1 state nodes (nx, N+1) of a phase, including the shared first node."""
        i = self.phases.index(phase)
        own = self.segment(phase, "X").read(w)
        if i == 0 or phase in self.restarts:
            return own
        prev = self.state_nodes(w, self.phases[i - 1])
        return np.hstack([prev[:, -1:], own])

    def get(self, w: np.ndarray, name: str, phase: str | None = None) -> np.ndarray:
        """Trajectory of a named block as (K, n) (states: N+1 nodes; u, y: N interval ends).

        With ``phase=None`` the phases are concatenated (state nodes shared at the switches are
        kept once). Parameters return a (n,) vector.
        """
        if phase is None:
            kind = self.kind_of(name)
            if kind == "parameter":
                return self.get(w, name, self.phases[0])
            phases = [ph for ph in self.phases if self.has(name, ph)]
            parts = [self.get(w, name, ph) for ph in phases]
            if kind == "state":
                parts = [
                    p if (i == 0 or ph in self.restarts) else p[1:]
                    for i, (ph, p) in enumerate(zip(phases, parts, strict=True))
                ]
            return np.vstack(parts)
        if phase not in self.phases:
            raise ProblemError(f"unknown phase '{phase}'; phases: {self.phases}")
        kind, rows = self._rows(name, phase)
        if kind == "parameter":
            return self.segment("", "P").read(w)[rows, 0]
        if kind == "state":
            return self.state_nodes(w, phase)[rows].T
        if kind == "control":
            return self.segment(phase, "U").read(w)[rows].T
        mat = self.segment(phase, "Y").read(w)[rows]
        if self.schemes[phase] == "radau3":
            mat = mat[:, 2::3]
        return mat.T

    def kind_of(self, name: str) -> str:
        """Kind ("state", "control", "parameter", "algebraic") of a named block."""
        for kind in ("state", "control", "parameter"):
            if name in self.rows[kind]:
                return kind
        if any(name in v for k, v in self.rows.items() if k.startswith("algebraic:")):
            return "algebraic"
        return self._rows(name, self.phases[0])[0]  # raises with the known names

    def has(self, name: str, phase: str) -> bool:
        """Whether a named block exists in a phase (phase-local algebraic blocks do not)."""
        try:
            self._rows(name, phase)
        except ProblemError:
            return False
        return True

    def set(self, w: np.ndarray, name: str, values, phase: str) -> None:
        """Write a trajectory (K, n) or a constant (n,) of a named block into w (warm starts).

        Trajectories with another number of samples are resampled linearly in normalised time.
        """
        kind, rows = self._rows(name, phase)
        n = rows.stop - rows.start
        if kind == "parameter":
            seg = self.segment("", "P")
            mat = seg.read(w)
            mat[rows, 0] = broadcast(values, 1, n, name)[0]
            seg.write(w, mat)
            return
        if kind == "state":
            seg = self.segment(phase, "X")
            shares_first = self.phases.index(phase) > 0 and phase not in self.restarts
            nodes = broadcast(values, self.grid[phase] + 1, n, name)
            mat = seg.read(w)
            mat[rows] = (nodes[1:] if shares_first else nodes).T
            seg.write(w, mat)
            if self.schemes[phase] == "radau3":
                xc = self.segment(phase, "Xc")
                cm = xc.read(w)
                inner = RADAU_TAU[1:3]  # the two collocation points inside an interval
                fine = np.concatenate([k + inner for k in range(self.grid[phase])])
                grid = np.arange(self.grid[phase] + 1)
                cm[rows] = np.array([np.interp(fine, grid, nodes[:, j]) for j in range(n)])
                xc.write(w, cm)
            return
        role = "U" if kind == "control" else "Y"
        seg = self.segment(phase, role)
        cols = seg.cols
        vals = broadcast(values, cols, n, name)
        mat = seg.read(w)
        mat[rows] = vals.T
        seg.write(w, mat)


def broadcast(values, k: int, n: int, name: str) -> np.ndarray:
    """Broadcast a scalar, (n,) or (K, n) array to (k, n), resampling K -> k linearly."""
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ProblemError(f"guess for '{name}' contains NaN or inf")
    if arr.ndim == 0 or arr.size == 1:
        return np.full((k, n), float(arr.reshape(-1)[0]))
    if arr.ndim == 1:
        if arr.size == n:
            return np.tile(arr, (k, 1))
        if n == 1:
            arr = arr.reshape(-1, 1)
        else:
            raise ShapeError(
                f"guess for '{name}': expected {n} values or (K, {n}), got {arr.shape}"
            )
    if arr.ndim != 2 or arr.shape[1] != n:
        raise ShapeError(f"guess for '{name}': expected shape (K, {n}), got {arr.shape}")
    if arr.shape[0] == k:
        return arr
    if arr.shape[0] == 1:
        return np.tile(arr, (k, 1))
    src = np.linspace(0.0, 1.0, arr.shape[0])
    dst = np.linspace(0.0, 1.0, k)
    return np.column_stack([np.interp(dst, src, arr[:, j]) for j in range(n)])


class Transcribed(Protocol):
    """What the NLP helpers (collocation, guesses, bounds and values) read of a transcription.

    :class:`toolkit.transcription.Transcription` is one; the helpers take this view, so the
    transcription imports them and none of them imports it back.

    Attributes:
        problem: The problem transcribed.
        layout: Layout of the decision vector.
        sym: casadi symbols by kind ("x", "xdot", "u", "p", "c", "s", "T", "t").
        nx, nu, np_, nc, ns: Sizes of the states, controls, parameters, constants, signals.
        n_p: Size of the NLP parameter vector.
        p_index: Where the constants ("c", a slice) and the penalty ("penalty", an index) sit
            in the NLP parameter vector.
        sig_slices: Phase name -> slice of its signals in the NLP parameter vector.
    """

    problem: Problem
    layout: Layout
    sym: dict[str, Any]
    nx: int
    nu: int
    np_: int
    nc: int
    ns: int
    n_p: int
    p_index: dict[str, Any]
    sig_slices: dict[str, slice]
