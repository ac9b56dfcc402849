"""A transcribed problem re-stated stage by stage, for structure-exploiting solvers (FATROP).

The implicit-Euler transcription evaluates everything of interval k at its end node: its
rows depend on x_k only through (x_{k+1} - x_k) / h. Lifting the end node into a stage
control z_k = x_{k+1} makes every row of interval k a function of stage k's variables
(x_k; u_k, y_k, z_k) and the gap explicit, x_{k+1} = z_k, which is the form Riccati-based
solvers (FATROP, HPIPM) need. The rows are the problem's own, evaluated through the
transcription's step function: nothing of the problem is restated by hand.

Each complementarity pair of the problem becomes an equality row holding its contact mode
fixed: ``m·a + (1 - m)·b = 0`` with ``m`` a parameter (1: side a at its bound, 0: side b),
so the stage-wise NLP is smooth (no bilinear penalty) and the pairs stay complementary.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from toolkit.errors import ProblemError
from toolkit.nlp_values import constant_row


class StagewiseError(ProblemError):
    """A problem the stage-wise (real-time) form cannot state."""


class StageNLP:
    """The stage-wise NLP of a one-phase implicit-Euler transcription.

    Variables, in stage order: ``[x_0, u_0, y_0, z_0, x_1, ..., z_{N-1}, x_N]``; parameters
    ``[NLP parameters of the transcription, x̂ (the fixed initial entries), m (one mode per
    pair)]``; rows per stage k: the fixed initial entries (k = 0), the interval's dynamics,
    equations, path rows and mode rows, then the gap ``x_{k+1} - z_k``; stage N: the terminal
    rows with a finite bound.

    Args:
        tr: the transcription (a :class:`toolkit.transcription.Transcription`).
        fixed_initial: which initial-state entries are given (the others are free).

    Raises:
        StagewiseError: several phases, Radau collocation, free durations, time-invariant
            parameters or external functions (the form has no place for them).
    """

    def __init__(self, tr, fixed_initial: np.ndarray):
        pr = tr.problem
        check_stagewise(tr)
        ph = pr.phases[0]
        self.tr, self.N = tr, ph.N
        self.nx, self.nu = tr.nx, tr.nu
        self.ny = pr.size("algebraic", ph)
        self.fixed_initial = np.asarray(fixed_initial, dtype=bool)
        step = tr.step_function(ph, 0)
        self.n_pairs_step = step.sparsity_out(3).numel()
        pn = ca.SX.sym("pn", tr.n_p)
        xhat = ca.SX.sym("xhat", int(self.fixed_initial.sum()))
        mode = ca.SX.sym("mode", self.n_pairs_step * self.N)
        self._build(step, pn, xhat, mode, ph)
        self.n_p_orig = tr.n_p

    def _build(self, step: ca.Function, pn, xhat, mode, ph) -> None:
        tr, N, nx, nu, ny = self.tr, self.N, self.nx, self.nu, self.ny
        C = pn[tr.p_index["c"]]
        if ph.duration_constant:
            T = C[constant_row(tr.problem, ph.duration_constant)]
        else:
            T = ca.SX(ph.duration)
        h = T / N
        ns = tr.ns
        sl = tr.sig_slices[ph.name]
        S = ca.reshape(pn[sl.start : sl.stop], ns, N + 1) if ns else ca.SX(0, N + 1)
        xs = [ca.SX.sym(f"x{k}", nx) for k in range(N + 1)]
        us = [ca.SX.sym(f"u{k}", nu) for k in range(N)]
        ys = [ca.SX.sym(f"y{k}", ny) for k in range(N)]
        zs = [ca.SX.sym(f"z{k}", nx) for k in range(N)]
        V, g, lbg, ubg, f = [], [], [], [], 0
        kinds = []  # per row: "init", "dyn", "eq", "path", "mode", "gap", "terminal"
        lo_path = np.concatenate([c[1] for c in ph.constraints]) if ph.constraints else []
        hi_path = np.concatenate([c[2] for c in ph.constraints]) if ph.constraints else []
        npair = self.n_pairs_step
        self.ng = []
        for k in range(N):
            V += [xs[k], us[k], ys[k], zs[k]]
            n0 = len(g)
            _rows(g, lbg, ubg, kinds, xs[k + 1] - zs[k], 0.0, 0.0, "gap")
            if k == 0 and xhat.numel():
                idx = np.where(self.fixed_initial)[0]
                _rows(g, lbg, ubg, kinds, xs[0][idx.tolist()] - xhat, 0.0, 0.0, "init")
            ins = (xs[k], zs[k], ca.SX(0, 1), ys[k], us[k], ca.SX(0, 1), C, S[:, k], S[:, k + 1])
            dyn, eq, path, a, b, cost = step(*ins, T, k * h)
            _rows(g, lbg, ubg, kinds, dyn, 0.0, 0.0, "dyn")
            _rows(g, lbg, ubg, kinds, eq, 0.0, 0.0, "eq")
            if path.numel():
                _rows(g, lbg, ubg, kinds, path, lo_path, hi_path, "path")
            if npair:
                m = mode[k * npair : (k + 1) * npair]
                _rows(g, lbg, ubg, kinds, m * a + (1 - m) * b, 0.0, 0.0, "mode")
            self.ng.append(sum(e.numel() for e in g[n0 + 1 :]))
            f = f + cost
        V.append(xs[N])
        n0 = len(g)
        self._terminal(xs[N], C, T, g, lbg, ubg, kinds)
        self.ng.append(sum(e.numel() for e in g[n0:]))
        f = f + self._terminal_cost(xs[N], C, T)
        self.w = ca.vertcat(*V)
        self.p = ca.vertcat(pn, xhat, mode)
        self.nlp = {"x": self.w, "p": self.p, "f": f, "g": ca.vertcat(*g)}
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.row_kind = np.concatenate(kinds)
        self._maps()

    def _terminal(self, xN, C, T, g, lbg, ubg, kinds) -> None:
        pr, sym = self.tr.problem, self.tr.sym
        ins = [sym["x"], sym["p"], sym["c"], sym["T"], sym["t"]]
        for expr, lo, hi in pr.terminal_constraints:
            fun = ca.Function("terminal", ins, [expr])
            val = fun(xN, ca.SX(0, 1), C, T, T)
            lo, hi = np.broadcast_to(lo, val.shape[0]), np.broadcast_to(hi, val.shape[0])
            keep = np.where(np.isfinite(lo) | np.isfinite(hi))[0]
            if keep.size:
                _rows(g, lbg, ubg, kinds, val[keep.tolist()], lo[keep], hi[keep], "terminal")

    def _terminal_cost(self, xN, C, T):
        pr, sym = self.tr.problem, self.tr.sym
        f, ins = 0, [sym["x"], sym["p"], sym["c"], sym["T"], sym["t"]]
        for expr in pr.terminal_costs:
            fun = ca.Function("terminal", ins, [expr])
            f = f + fun(xN, ca.SX(0, 1), C, T, T)
        return f

    def _maps(self) -> None:
        """Index maps between the transcription's decision vector and the stage-wise one."""
        lay, ph = self.tr.layout, self.tr.problem.phases[0].name
        N, nx, nu, ny = self.N, self.nx, self.nu, self.ny
        X, Y, U = (lay.segment(ph, r) for r in ("X", "Y", "U"))
        stage = nx + nu + ny + nx
        orig_of_lift = np.empty(N * stage + nx, dtype=int)
        for k in range(N):
            o = k * stage
            orig_of_lift[o : o + nx] = X.offset + k * nx + np.arange(nx)
            orig_of_lift[o + nx : o + nx + nu] = U.offset + k * nu + np.arange(nu)
            orig_of_lift[o + nx + nu : o + nx + nu + ny] = Y.offset + k * ny + np.arange(ny)
            orig_of_lift[o + nx + nu + ny : o + stage] = X.offset + (k + 1) * nx + np.arange(nx)
        orig_of_lift[N * stage :] = X.offset + N * nx + np.arange(nx)
        self.orig_of_lift = orig_of_lift
        lift_of_orig = np.empty(lay.size, dtype=int)
        lift_of_orig[orig_of_lift] = np.arange(orig_of_lift.size)  # z_k wins over x_{k+1}
        self.lift_of_orig = lift_of_orig
        self.z_index = np.concatenate(
            [k * stage + nx + nu + ny + np.arange(nx) for k in range(N)]
        ).astype(int)
        self.stage_size = stage

    # ------------------------------------------------------------------ values
    def lift(self, w: np.ndarray) -> np.ndarray:
        """The stage-wise decision vector of a transcription vector."""
        return np.asarray(w, dtype=float)[self.orig_of_lift]

    def unlift(self, v: np.ndarray) -> np.ndarray:
        """The transcription vector of a stage-wise one (each x_{k+1} taken from z_k)."""
        w = np.zeros(self.tr.layout.size)
        w[self.orig_of_lift] = v
        w[self.orig_of_lift[self.z_index]] = v[self.z_index]
        return w

    def bounds(self, lbx: np.ndarray, ubx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Stage-wise bounds: the transcription's on u, y, z and x_N; x_0 ... x_{N-1} free.

        The initial state enters through the "init" rows, the states through their copies z.
        """
        lo, hi = self.lift(lbx), self.lift(ubx)
        stage, nx = self.stage_size, self.nx
        for k in range(self.N):
            lo[k * stage : k * stage + nx] = -np.inf
            hi[k * stage : k * stage + nx] = np.inf
        lo[self.N * stage :], hi[self.N * stage :] = -np.inf, np.inf
        return lo, hi


def _rows(g, lbg, ubg, kinds, expr, lo, hi, kind: str) -> None:
    n = expr.numel()
    g.append(expr)
    lbg.append(np.broadcast_to(np.asarray(lo, dtype=float), n).copy())
    ubg.append(np.broadcast_to(np.asarray(hi, dtype=float), n).copy())
    kinds.append(np.full(n, kind))


def check_stagewise(tr) -> None:
    """Refuse a transcription the stage-wise form cannot state (StagewiseError, naming why)."""
    pr = tr.problem
    if len(pr.phases) != 1:
        raise StagewiseError(f"the stage-wise form takes one phase, '{pr.name}' has "
                             f"{len(pr.phases)}")  # fmt: skip
    ph = pr.phases[0]
    if ph.scheme != "implicit_euler":
        raise StagewiseError(f"the stage-wise form needs implicit Euler, phase '{ph.name}' "
                             f"uses {ph.scheme}")  # fmt: skip
    if ph.free_duration:
        raise StagewiseError(f"phase '{ph.name}' has a free duration: the stage-wise form "
                             "needs a fixed or constant one")  # fmt: skip
    if tr.np_:
        raise StagewiseError("the stage-wise form has no place for time-invariant parameters")
    if ph.externals:
        raise StagewiseError("the stage-wise form cannot take external functions")
