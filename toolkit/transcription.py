"""Problem → casadi NLP: implicit Euler or Radau IIA per phase, per-step Functions mapped."""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from toolkit import guess as _guess
from toolkit import nlp_values
from toolkit.collocation import RADAU_B, RADAU_D, step_function
from toolkit.complementarity import normalize_reformulation
from toolkit.errors import ProblemError
from toolkit.layout import Layout
from toolkit.phase import Phase
from toolkit.problem import Problem

__all__ = ["RADAU_B", "RADAU_D", "GroupIndex", "Transcription"]


@dataclass
class GroupIndex:
    """Index ranges of the NLP constraint vector, by group ("dynamics", "equations", ...)."""

    ranges: dict[str, list[tuple[int, int]]] = field(default_factory=dict)

    def add(self, group: str, start: int, stop: int) -> None:
        """Record a range."""
        self.ranges.setdefault(group, []).append((start, stop))

    def take(self, g: np.ndarray, group: str) -> np.ndarray:
        """Entries of a constraint vector that belong to a group."""
        parts = [g[a:b] for a, b in self.ranges.get(group, [])]
        return np.concatenate(parts) if parts else np.zeros(0)


class Transcription:
    """The NLP of a Problem for one complementarity reformulation.

    Attributes:
        nlp: dict with casadi MX "x", "p", "f", "g" for nlpsol.
        layout: Layout of the decision vector.
        lbg, ubg: constraint bounds (complementarity rows get their δ at solve time).
        groups: constraint index ranges by group.
        n_pairs: number of scalar complementarity pairs over all grid points.
        comp_fun: casadi Function (w, p) -> (a, b) sides of all pairs.
    """

    def __init__(self, problem: Problem, reformulation: str = "per_pair"):
        problem.validate()
        self.problem = problem
        self.reformulation = normalize_reformulation(reformulation)
        pr = problem
        self.sym = {
            "xdot": pr.xdot(),
            "x": pr.vector("state"),
            "u": pr.vector("control"),
            "p": pr.vector("parameter"),
            "c": pr.vector("constant"),
            "s": pr.vector("signal"),
            "T": ca.vertcat(*[ph.T for ph in pr.phases]),
            "t": pr.t,
        }
        self.nx, self.nu = pr.size("state"), pr.size("control")
        self.np_, self.nc, self.ns = pr.size("parameter"), pr.size("constant"), pr.size("signal")
        self._build_layout()
        self._build_nlp()

    # ------------------------------------------------------------------ layout
    def _build_layout(self) -> None:
        pr, lay = self.problem, Layout()
        lay.rows["state"] = self._rows(pr.names("state"))
        lay.rows["control"] = self._rows(pr.names("control"))
        lay.rows["parameter"] = self._rows(pr.names("parameter"))
        for i, ph in enumerate(pr.phases):
            ny = pr.size("algebraic", ph)
            lay.rows[f"algebraic:{ph.name}"] = self._rows(pr.names("algebraic", ph))
            lay.phases.append(ph.name)
            lay.grid[ph.name] = ph.N
            lay.schemes[ph.name] = ph.scheme
            if i > 0 and not ph.continuous:
                lay.restarts.add(ph.name)
            lay.add(ph.name, "X", self.nx, ph.N + 1 if (i == 0 or not ph.continuous) else ph.N)
            d = 3 if ph.scheme == "radau3" else 1
            if d == 3:
                lay.add(ph.name, "Xc", self.nx, 2 * ph.N)
            lay.add(ph.name, "Y", ny, d * ph.N)
            lay.add(ph.name, "U", self.nu, ph.N)
        lay.add("", "P", self.np_, 1)
        lay.free_T = [ph.name for ph in pr.phases if ph.free_duration]
        lay.add("", "T", len(lay.free_T), 1)
        self.layout = lay

    def _rows(self, names: list[str]) -> dict[str, slice]:
        out, k = {}, 0
        for n in names:
            sz = self.problem.blocks[n].size
            out[n] = slice(k, k + sz)
            k += sz
        return out

    # ------------------------------------------------------------------ steps
    def step_function(self, ph: Phase, idx: int) -> ca.Function:
        """One grid interval of phase ``idx`` (see :func:`toolkit.collocation.step_function`)."""
        return step_function(self, ph, idx)

    # ------------------------------------------------------------------ NLP
    def _build_nlp(self) -> None:
        pr, lay = self.problem, self.layout
        w = ca.MX.sym("w", lay.size)
        nsig = sum(self.ns * (ph.N + 1) for ph in pr.phases)
        pn = ca.MX.sym("p", self.nc + nsig + 1)
        self.p_index = {"c": slice(0, self.nc), "penalty": self.nc + nsig}
        P = self._mat(w, "", "P")[:, 0]
        C = pn[self.p_index["c"]]
        b = _Build(w, pn, P, C, self._durations_mx(w, C), sig_off=self.nc)
        self.sig_slices = {}
        for idx, ph in enumerate(pr.phases):
            self._add_phase(b, idx, ph)
        self._add_terminal(b)
        self.n_pairs = int(sum(x.numel() for x in b.a_all))
        self.nlp = {"x": w, "p": pn, "f": b.f, "g": ca.vertcat(*b.g) if b.g else ca.MX(0, 1)}
        self.lbg = np.concatenate(b.lbg) if b.lbg else np.zeros(0)
        self.ubg = np.concatenate(b.ubg) if b.ubg else np.zeros(0)
        self.groups = b.groups
        A = ca.vertcat(*b.a_all) if b.a_all else ca.MX(0, 1)
        B = ca.vertcat(*b.b_all) if b.b_all else ca.MX(0, 1)
        self.comp_fun = ca.Function("comp_sides", [w, pn], [A, B])
        self.g_fun = ca.Function("g", [w, pn], [self.nlp["g"]])
        self.n_p = pn.numel()

    def _durations_mx(self, w: ca.MX, C: ca.MX) -> ca.MX:
        """Phase durations [s]: free ones from w, constant ones from the NLP parameters."""
        Tfree = self._mat(w, "", "T")
        Ts, free_i = [], 0
        for ph in self.problem.phases:
            if ph.free_duration:
                Ts.append(Tfree[free_i])
                free_i += 1
            elif ph.duration_constant is not None:
                Ts.append(C[self._constant_row(ph.duration_constant)])
            else:
                Ts.append(ca.MX(ph.duration))
        return ca.vertcat(*Ts)

    def _add_phase(self, b: _Build, idx: int, ph: Phase) -> None:
        """Dynamics, equations, path, external and complementarity rows and cost of a phase."""
        N, w = ph.N, b.w
        Xown = self._mat(w, ph.name, "X")
        X = Xown if (idx == 0 or not ph.continuous) else ca.horzcat(b.x_last, Xown)
        b.x_last = X[:, N]
        S = ca.reshape(b.pn[b.sig_off : b.sig_off + self.ns * (N + 1)], self.ns, N + 1)
        self.sig_slices[ph.name] = slice(b.sig_off, b.sig_off + self.ns * (N + 1))
        b.sig_off += self.ns * (N + 1)
        Y = self._mat(w, ph.name, "Y")
        U = self._mat(w, ph.name, "U")
        d = 3 if ph.scheme == "radau3" else 1
        Yc = ca.reshape(Y, Y.shape[0] * d, N) if d == 3 else Y
        Xc = ca.reshape(self._mat(w, ph.name, "Xc"), 2 * self.nx, N) if d == 3 else ca.MX(0, N)
        T = b.T
        h = T[idx] / N
        t0s = b.t_start + h * ca.DM(np.arange(N)).T
        step = self.step_function(ph, idx).map(N, "serial")
        out = step(X[:, :N], X[:, 1:], Xc, Yc, U, b.P, b.C, S[:, :N], S[:, 1:], T, t0s)
        dyn, eq, path, a, bs, cost = out
        for name, expr in (("dynamics", dyn), ("equations", eq)):
            if expr.numel():
                b.add(name, ca.vec(expr), np.zeros(expr.numel()), np.zeros(expr.numel()))
        if path.numel():
            lo = np.concatenate([c[1] for c in ph.constraints])
            hi = np.concatenate([c[2] for c in ph.constraints])
            b.add("path", ca.vec(path), np.tile(lo, d * N), np.tile(hi, d * N))
        y_end = Yc[-Y.shape[0] :, :] if d == 3 else Y
        for fun, args, lo, hi in ph.externals:
            out_e = self._external(ph, fun, args, (X[:, 1:], y_end, U, S[:, 1:], t0s + h), b)
            b.add("path", ca.vec(out_e), np.tile(lo, N), np.tile(hi, N))
        if a.numel():
            self._add_pairs(b, a, bs)
        b.f = b.f + ca.sum2(cost)
        b.t_start = b.t_start + T[idx]

    def _external(self, ph: Phase, fun: ca.Function, args, grid, b: _Build) -> ca.MX:
        """An external Function mapped over the interval ends of a phase."""
        pr, N = self.problem, ph.N
        X1, y_end, U, S1, t_end = grid
        point = (
            [self.sym[k] for k in ("x",)]
            + [pr.vector("algebraic", ph)]
            + [self.sym[k] for k in ("u", "p", "c", "s", "T", "t")]
        )
        argfun = ca.Function("external_args", point, args)
        vals = argfun.map(N)(X1, y_end, U, b.P, b.C, S1, b.T, t_end)
        vals = [vals] if isinstance(vals, ca.MX) else list(vals)
        out_e = fun.map(N)(*vals)
        return out_e[0] if isinstance(out_e, (list, tuple)) else out_e

    def _add_pairs(self, b: _Build, a: ca.MX, bs: ca.MX) -> None:
        """Complementarity rows (per pair, per step) or the penalty term of one phase."""
        prod = a * bs
        b.a_all.append(ca.vec(a))
        b.b_all.append(ca.vec(bs))
        if self.reformulation == "per_pair":
            rows = ca.vec(prod)
        elif self.reformulation == "per_step":
            rows = ca.sum1(prod).T
        else:
            b.f = b.f + b.pn[self.p_index["penalty"]] * ca.sum1(ca.sum2(prod))
            return
        b.add(
            "complementarity", rows, np.full(rows.numel(), -np.inf), np.full(rows.numel(), np.inf)
        )

    def _add_terminal(self, b: _Build) -> None:
        """Terminal constraints and costs on the last node."""
        pr, xs = self.problem, self.sym
        term_in = [xs["x"], xs["p"], xs["c"], xs["T"], xs["t"]]
        for expr, lo, hi in pr.terminal_constraints:
            val = self._terminal_fun(term_in, expr)(b.x_last, b.P, b.C, b.T, b.t_start)
            b.add("terminal", val, lo, hi)
        for expr in pr.terminal_costs:
            b.f = b.f + self._terminal_fun(term_in, expr)(b.x_last, b.P, b.C, b.T, b.t_start)

    def _constant_row(self, name: str) -> int:
        return nlp_values.constant_row(self.problem, name)

    def _terminal_fun(self, ins, expr) -> ca.Function:
        try:
            return ca.Function("terminal", ins, [expr])
        except RuntimeError as exc:
            raise ProblemError(
                "terminal constraint/cost may depend only on states, parameters, constants, "
                "durations and t"
            ) from exc

    def _mat(self, w: ca.MX, phase: str, role: str) -> ca.MX:
        seg = self.layout.segment(phase, role)
        return ca.reshape(w[seg.offset : seg.stop], seg.rows, seg.cols)

    # ------------------------------------------------------------------ numeric helpers
    def bounds(self, initial: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds lbx, ubx, with the initial state fixed (overrides by name)."""
        return nlp_values.variable_bounds(self, initial)

    def initial_state(self, initial: dict | None = None) -> np.ndarray:
        """Stacked initial state (NaN where free), with per-block overrides."""
        return nlp_values.initial_state(self.problem, initial)

    def parameters(
        self, constants: dict | None = None, signals: dict | None = None, penalty: float = 0.0
    ) -> np.ndarray:
        """The NLP parameter vector from constants (defaults overridden) and signals."""
        return nlp_values.parameter_vector(self, constants, signals, penalty)

    def default_guess(self) -> np.ndarray:
        """Initial guess from the declared guesses, bounds, initial and final values."""
        return _guess.default_guess(self)

    def durations(self, w: np.ndarray, pv: np.ndarray | None = None) -> dict[str, float]:
        """Phase durations [s] at a decision vector (and NLP parameters for constant ones)."""
        return nlp_values.durations(self, w, pv)


@dataclass
class _Build:
    """What the NLP build accumulates: constraint rows, cost, pair sides, the last node."""

    w: ca.MX
    pn: ca.MX
    P: ca.MX
    C: ca.MX
    T: ca.MX
    f: object = 0
    g: list = field(default_factory=list)
    lbg: list = field(default_factory=list)
    ubg: list = field(default_factory=list)
    groups: GroupIndex = field(default_factory=GroupIndex)
    a_all: list = field(default_factory=list)
    b_all: list = field(default_factory=list)
    x_last: ca.MX | None = None
    t_start: ca.MX = field(default_factory=lambda: ca.MX(0))
    sig_off: int = 0
    ng: int = 0

    def add(self, group: str, expr: ca.MX, lo: np.ndarray, hi: np.ndarray) -> None:
        """Append constraint rows ``lo <= expr <= hi`` to a group."""
        self.g.append(expr)
        self.lbg.append(lo)
        self.ubg.append(hi)
        self.groups.add(group, self.ng, self.ng + expr.numel())
        self.ng += expr.numel()
