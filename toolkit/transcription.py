"""Problem → casadi NLP: implicit Euler or Radau IIA per phase, per-step Functions mapped."""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from toolkit.complementarity import normalize_reformulation, pair_sides
from toolkit.errors import ProblemError
from toolkit.layout import RADAU_TAU, Layout, _broadcast
from toolkit.problem import Phase, Problem, as_column


def _radau_matrices() -> tuple[np.ndarray, np.ndarray]:
    """Derivative matrix D (3x4: d/dτ of the Lagrange basis at the 3 points) and weights b (3)."""
    tau = RADAU_TAU
    D = np.zeros((3, 4))
    b = np.zeros(3)
    for i in range(4):
        others = [tau[m] for m in range(4) if m != i]
        poly = np.poly1d(others, r=True) / np.prod([tau[i] - o for o in others])
        dp = poly.deriv()
        for j in range(1, 4):
            D[j - 1, i] = dp(tau[j])
        if i >= 1:
            b[i - 1] = poly.integ()(1.0) - poly.integ()(0.0)
    return D, b


RADAU_D, RADAU_B = _radau_matrices()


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

    # ------------------------------------------------------------------ point functions
    def _point_function(self, ph: Phase) -> ca.Function:
        """F(xdot, x, y, u, p, c, s, T, t) -> (dyn, eq, path, a, b, cost) at one point."""
        pr, s = self.problem, self.sym
        y = pr.vector("algebraic", ph)
        dyn = ca.vertcat(*ph.dae_rows) if ph.dae_rows else ca.SX(0, 1)
        eq = ca.vertcat(*ph.equations) if ph.equations else ca.SX(0, 1)
        path = ca.vertcat(*[c[0] for c in ph.constraints]) if ph.constraints else ca.SX(0, 1)
        a, b = pair_sides(ph.pairs, self.layout.rows[f"algebraic:{ph.name}"], y)
        cost = ca.sum1(ca.vertcat(*ph.costs)) if ph.costs else ca.SX(0)
        ins = [s["xdot"], s["x"], y, s["u"], s["p"], s["c"], s["s"], s["T"], s["t"]]
        try:
            return ca.Function(f"point_{ph.name}", ins, [dyn, eq, path, a, b, cost])
        except RuntimeError as exc:
            raise ProblemError(
                f"phase '{ph.name}': expression uses a symbol of another phase "
                f"({str(exc).splitlines()[0][:200]})"
            ) from exc

    def _step_function(self, ph: Phase, idx: int) -> ca.Function:
        """One grid interval of a phase as an SX Function (inlined point evaluations)."""
        F = self._point_function(ph)
        nx, ny = self.nx, self.problem.size("algebraic", ph)
        x0, x1 = ca.SX.sym("x0", nx), ca.SX.sym("x1", nx)
        u, p, c = ca.SX.sym("u", self.nu), ca.SX.sym("p", self.np_), ca.SX.sym("c", self.nc)
        s0, s1 = ca.SX.sym("s0", self.ns), ca.SX.sym("s1", self.ns)
        T, t0 = ca.SX.sym("T", len(self.problem.phases)), ca.SX.sym("t0")
        h = T[idx] / ph.N
        if ph.scheme == "implicit_euler":
            y = ca.SX.sym("y", ny)
            dyn, eq, path, a, b, cost = F((x1 - x0) / h, x1, y, u, p, c, s1, T, t0 + h)
            ins = [x0, x1, ca.SX(0, 1), y, u, p, c, s0, s1, T, t0]
            return ca.Function(f"step_{ph.name}", ins, [h * dyn, eq, path, a, b, h * cost])
        xc = ca.SX.sym("xc", nx, 2)
        y = ca.SX.sym("y", ny, 3)
        pts = [x0, xc[:, 0], xc[:, 1], x1]
        outs = [[] for _ in range(6)]
        for j in range(3):
            xd = sum(RADAU_D[j, i] * pts[i] for i in range(4)) / h
            tau = RADAU_TAU[j + 1]
            sj = (1 - tau) * s0 + tau * s1
            res = F(xd, pts[j + 1], y[:, j], u, p, c, sj, T, t0 + tau * h)
            for k in range(6):
                outs[k].append(res[k])
        cost = h * sum(RADAU_B[j] * outs[5][j] for j in range(3))
        dyn = h * ca.vertcat(*outs[0])
        ins = [x0, x1, ca.vec(xc), ca.vec(y), u, p, c, s0, s1, T, t0]
        return ca.Function(
            f"step_{ph.name}",
            ins,
            [dyn, ca.vertcat(*outs[1]), ca.vertcat(*outs[2]), ca.SX(0, 1), ca.SX(0, 1), cost],
        )

    # ------------------------------------------------------------------ NLP
    def _build_nlp(self) -> None:
        pr, lay = self.problem, self.layout
        w = ca.MX.sym("w", lay.size)
        nsig = sum(self.ns * (ph.N + 1) for ph in pr.phases)
        pn = ca.MX.sym("p", self.nc + nsig + 1)
        self.p_index = {"c": slice(0, self.nc), "penalty": self.nc + nsig}
        P = self._mat(w, "", "P")[:, 0]
        Tfree = self._mat(w, "", "T")
        C = pn[self.p_index["c"]]
        Ts, free_i = [], 0
        for ph in pr.phases:
            if ph.free_duration:
                Ts.append(Tfree[free_i])
                free_i += 1
            elif ph.duration_constant is not None:
                Ts.append(C[self._constant_row(ph.duration_constant)])
            else:
                Ts.append(ca.MX(ph.duration))
        T = ca.vertcat(*Ts)
        g, lbg, ubg, groups = [], [], [], GroupIndex()
        f = 0
        a_all, b_all = [], []
        ng = 0
        sig_off = self.nc
        t_start = ca.MX(0)
        X_prev_last = None
        self.sig_slices = {}
        for idx, ph in enumerate(pr.phases):
            N = ph.N
            Xown = self._mat(w, ph.name, "X")
            X = Xown if (idx == 0 or not ph.continuous) else ca.horzcat(X_prev_last, Xown)
            X_prev_last = X[:, N]
            S = ca.reshape(pn[sig_off : sig_off + self.ns * (N + 1)], self.ns, N + 1)
            self.sig_slices[ph.name] = slice(sig_off, sig_off + self.ns * (N + 1))
            sig_off += self.ns * (N + 1)
            Y = self._mat(w, ph.name, "Y")
            U = self._mat(w, ph.name, "U")
            d = 3 if ph.scheme == "radau3" else 1
            Yc = ca.reshape(Y, Y.shape[0] * d, N) if d == 3 else Y
            Xc = ca.reshape(self._mat(w, ph.name, "Xc"), 2 * self.nx, N) if d == 3 else ca.MX(0, N)
            h = T[idx] / N
            t0s = t_start + h * ca.DM(np.arange(N)).T
            step = self._step_function(ph, idx).map(N, "serial")
            out = step(X[:, :N], X[:, 1:], Xc, Yc, U, P, C, S[:, :N], S[:, 1:], T, t0s)
            dyn, eq, path, a, b, cost = out
            for name, expr, lo, hi in (
                ("dynamics", dyn, 0.0, 0.0),
                ("equations", eq, 0.0, 0.0),
            ):
                if expr.numel():
                    g.append(ca.vec(expr))
                    lbg.append(np.full(expr.numel(), lo))
                    ubg.append(np.full(expr.numel(), hi))
                    groups.add(name, ng, ng + expr.numel())
                    ng += expr.numel()
            if path.numel():
                lo = np.concatenate([c[1] for c in ph.constraints])
                hi = np.concatenate([c[2] for c in ph.constraints])
                g.append(ca.vec(path))
                lbg.append(np.tile(lo, d * N))
                ubg.append(np.tile(hi, d * N))
                groups.add("path", ng, ng + path.numel())
                ng += path.numel()
            for fun, args, lo, hi in ph.externals:
                point = (
                    [self.sym[k] for k in ("x",)]
                    + [pr.vector("algebraic", ph)]
                    + [self.sym[k] for k in ("u", "p", "c", "s", "T", "t")]
                )
                argfun = ca.Function("external_args", point, args)
                y_end = Yc[-Y.shape[0] :, :] if d == 3 else Y
                vals = argfun.map(N)(X[:, 1:], y_end, U, P, C, S[:, 1:], T, t0s + h)
                vals = [vals] if isinstance(vals, ca.MX) else list(vals)
                out_e = fun.map(N)(*vals)
                out_e = out_e[0] if isinstance(out_e, (list, tuple)) else out_e
                g.append(ca.vec(out_e))
                lbg.append(np.tile(lo, N))
                ubg.append(np.tile(hi, N))
                groups.add("path", ng, ng + out_e.numel())
                ng += out_e.numel()
            if a.numel():
                prod = a * b
                a_all.append(ca.vec(a))
                b_all.append(ca.vec(b))
                if self.reformulation == "per_pair":
                    rows = ca.vec(prod)
                elif self.reformulation == "per_step":
                    rows = ca.sum1(prod).T
                else:
                    rows = None
                    f = f + pn[self.p_index["penalty"]] * ca.sum1(ca.sum2(prod))
                if rows is not None:
                    g.append(rows)
                    lbg.append(np.full(rows.numel(), -np.inf))
                    ubg.append(np.full(rows.numel(), np.inf))
                    groups.add("complementarity", ng, ng + rows.numel())
                    ng += rows.numel()
            f = f + ca.sum2(cost)
            t_start = t_start + T[idx]
        # terminal constraints and costs
        xs = self.sym
        term_in = [xs["x"], xs["p"], xs["c"], xs["T"], xs["t"]]
        for expr, lo, hi in pr.terminal_constraints:
            fun = self._terminal_fun(term_in, expr)
            val = fun(X_prev_last, P, C, T, t_start)
            g.append(val)
            lbg.append(lo)
            ubg.append(hi)
            groups.add("terminal", ng, ng + val.numel())
            ng += val.numel()
        for expr in pr.terminal_costs:
            f = f + self._terminal_fun(term_in, expr)(X_prev_last, P, C, T, t_start)
        self.n_pairs = int(sum(x.numel() for x in a_all))
        self.nlp = {"x": w, "p": pn, "f": f, "g": ca.vertcat(*g) if g else ca.MX(0, 1)}
        self.lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self.ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        self.groups = groups
        A = ca.vertcat(*a_all) if a_all else ca.MX(0, 1)
        B = ca.vertcat(*b_all) if b_all else ca.MX(0, 1)
        self.comp_fun = ca.Function("comp_sides", [w, pn], [A, B])
        self.g_fun = ca.Function("g", [w, pn], [self.nlp["g"]])
        self.n_p = pn.numel()

    def _constant_row(self, name: str) -> int:
        k = 0
        for n in self.problem.names("constant"):
            if n == name:
                return k
            k += self.problem.blocks[n].size
        raise ProblemError(f"unknown constant '{name}'")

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
        pr, lay = self.problem, self.layout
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
        # initial values of phases that restart (independent experiments)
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
        # initial condition on the first node
        first = lay.segment(pr.phases[0].name, "X")
        x0 = self.initial_state(initial)
        free = np.isnan(x0)
        lbx[first.offset : first.offset + self.nx] = np.where(
            free, lbx[first.offset : first.offset + self.nx], x0
        )
        ubx[first.offset : first.offset + self.nx] = np.where(
            free, ubx[first.offset : first.offset + self.nx], x0
        )
        return lbx, ubx

    def initial_state(self, initial: dict | None = None) -> np.ndarray:
        """Stacked initial state (NaN where free), with per-block overrides."""
        pr = self.problem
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

    def parameters(
        self, constants: dict | None = None, signals: dict | None = None, penalty: float = 0.0
    ) -> np.ndarray:
        """The NLP parameter vector from constants (defaults overridden) and signals."""
        pr = self.problem
        pv = np.zeros(self.n_p)
        constants = dict(constants or {})
        k = 0
        for n in pr.names("constant"):
            blk = pr.blocks[n]
            val = constants.pop(n, blk.value)
            arr = np.asarray(val, dtype=float).reshape(-1)
            if arr.size == 1:
                arr = np.full(blk.size, arr[0])
            if arr.size != blk.size or not np.all(np.isfinite(arr)):
                raise ProblemError(f"constant '{n}': need {blk.size} finite values")
            pv[k : k + blk.size] = arr
            k += blk.size
        if constants:
            raise ProblemError(f"values given for unknown constants {sorted(constants)}")
        signals = dict(signals or {})
        names = pr.names("signal")
        missing = [n for n in names if n not in signals]
        if missing:
            raise ProblemError(f"no values given for signals {missing}")
        extra = set(signals) - set(names)
        if extra:
            raise ProblemError(f"values given for unknown signals {sorted(extra)}")
        for ph in pr.phases:
            sl = self.sig_slices[ph.name]
            mat = np.zeros((self.ns, ph.N + 1))
            r = 0
            for n in names:
                blk = pr.blocks[n]
                val = signals[n]
                if isinstance(val, dict):
                    if ph.name not in val:
                        raise ProblemError(f"signal '{n}': no values for phase '{ph.name}'")
                    val = val[ph.name]
                elif len(pr.phases) > 1:
                    raise ProblemError(f"signal '{n}': give a dict phase -> (N+1, n) array")
                arr = np.asarray(val, dtype=float)
                if arr.ndim == 1 and blk.size == 1:
                    arr = arr[:, None]
                if arr.shape != (ph.N + 1, blk.size):
                    raise ProblemError(
                        f"signal '{n}' in phase '{ph.name}': expected shape "
                        f"({ph.N + 1}, {blk.size}), got {arr.shape}"
                    )
                if not np.all(np.isfinite(arr)):
                    raise ProblemError(f"signal '{n}': contains NaN or inf")
                mat[r : r + blk.size] = arr.T
                r += blk.size
            pv[sl] = mat.T.reshape(-1)
        pv[self.p_index["penalty"]] = penalty
        return pv

    def default_guess(self) -> np.ndarray:
        """Initial guess from the declared guesses, bounds, initial and final values."""
        pr, lay = self.problem, self.layout
        w = np.zeros(lay.size)
        total = sum(ph.N for ph in pr.phases)
        k0 = 0
        finals = {}
        for expr, lo, hi in pr.terminal_constraints:
            for n in pr.names("state"):
                sym = pr.blocks[n].sym
                if expr.shape == sym.shape and ca.is_equal(expr, sym) and np.allclose(lo, hi):
                    finals[n] = lo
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

    def durations(self, w: np.ndarray, pv: np.ndarray | None = None) -> dict[str, float]:
        """Phase durations [s] at a decision vector (and NLP parameters for constant ones)."""
        seg = self.layout.segment("", "T")
        out = {}
        i = 0
        for ph in self.problem.phases:
            if ph.free_duration:
                out[ph.name] = float(w[seg.offset + i])
                i += 1
            elif ph.duration_constant is not None and pv is not None:
                out[ph.name] = float(pv[self._constant_row(ph.duration_constant)])
            else:
                out[ph.name] = float(ph.duration)
        return out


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
    return _broadcast(arr, len(frac), n, name)
