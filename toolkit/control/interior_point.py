"""The interior-point iterations of the re-plan path (:mod:`toolkit.control.interior`).

The NLP Ipopt gets (:attr:`toolkit.transcription.Transcription.nlp`, nothing restated by hand)
in Ipopt's form (a slack per inequality row, the bounds under a log barrier) and a primal-dual
interior-point method whose iterations are casadi graphs: the KKT matrix and residuals of the
NLP's own derivatives, casadi's ``ldl`` for the step, the fraction-to-the-boundary rule, and
Fiacco-McCormick's monotone barrier update (μ ← max(tol/10, min(μ/5, μ^1.5)) once the barrier
problem is solved to 10μ). ``interior_per_call`` iterations are one casadi Function call, each
iteration a conditional (casadi's Switch): an iterate that meets the tolerances is held by the
remaining iterations of its call at the cost of a copy, and no further call is made. A
converged point is tested for a minimum by the KKT matrix's inertia (a saddle is not
converged). There is no line search and no inertia correction during the iterations. The KKT
evaluation runs on casadi's virtual machine, or compiled (``interior_compile``).
"""

from __future__ import annotations

import contextlib
import io
import math
import re
import sys
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.control.compiled import Compiled
from toolkit.errors import ProblemError

_LDL_ZERO = "LDL factorization has zeros in D"
"""casadi's warning (on sys.stderr) when a KKT matrix was singular: that attempt has failed."""
_LDL_WARNING = re.compile(r"[^\n]*" + re.escape(_LDL_ZERO) + r"[^\n]*\n?")


class InteriorError(ProblemError):
    """A problem the interior-point path cannot take."""


@dataclass(frozen=True)
class Interior:
    """Settings of the interior-point path (``Replanning(replan_solver="interior")``).

    Attributes:
        interior_iterations: iterations before the re-plan falls back to the full MPCC.
        interior_per_call: iterations per casadi call (the loop checks convergence between
            calls; more per call: less overhead, more iterations run past convergence).
        interior_tol: tolerance of the scaled KKT error (Ipopt's ``tol`` measure) [-].
        interior_mu_init: the initial barrier parameter (the warm start is near a
            solution) [-].
        interior_bound_push: how far a warm start on a bound is moved inside it, relative to
            max(1, |bound|) [-].
        interior_retry_mu: a failed attempt is tried once more from the same start with
            this larger initial barrier parameter, before the fallback (None: no retry) [-].
        interior_fallback: solve the full MPCC with Ipopt when the path fails; without it the
            failed plan is returned (and not followed).
        interior_compile: compile the iterations' KKT evaluation with gcc
            (:mod:`toolkit.control.compiled`): ~3x faster to evaluate (a re-plan's CPU ~0.7x)
            after 5-20 s of compiling per problem structure, in a thread (iterations run on
            casadi's virtual machine until then; ``prepare`` waits for it). Needs gcc on the
            PATH.
    """

    interior_iterations: int = 30
    interior_per_call: int = 6
    interior_tol: float = 1e-8
    interior_mu_init: float = 1e-4
    interior_bound_push: float = 1e-9
    interior_retry_mu: float | None = 1e-2
    interior_fallback: bool = True
    interior_compile: bool = False

    def __post_init__(self) -> None:
        for name in ("interior_fallback", "interior_compile"):
            if not isinstance(getattr(self, name), bool):
                raise ProblemError(f"{name} must be True or False, got {getattr(self, name)!r}")
        for name in ("interior_iterations", "interior_per_call"):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                raise ProblemError(f"{name} must be an integer >= 1, got {v!r}")
        for name in ("interior_tol", "interior_mu_init", "interior_bound_push",
                     "interior_retry_mu"):  # fmt: skip
            v = getattr(self, name)
            if name == "interior_retry_mu" and v is None:
                continue
            if not (isinstance(v, int | float) and math.isfinite(v) and 0 < v < 1):
                raise ProblemError(f"{name} must be a number in (0, 1), got {v!r}")

    def calls(self) -> int:
        """Casadi calls at most: ``interior_iterations`` rounded up to whole calls."""
        return -(-self.interior_iterations // self.interior_per_call)


@dataclass
class InteriorResult:
    """What :meth:`InteriorPoint.solve` found.

    Attributes:
        w: the decision vector.
        lam_g: constraint multipliers (casadi's sign convention).
        lam_x: bound multipliers (casadi's sign: positive at an upper bound).
        iterations: steps taken until the tolerances were met (or all that ran; a step that
            broke down, NaN or overflow, ends them).
        converged: whether the scaled KKT error met ``interior_tol``, the rows the
            feasibility tolerance, and the KKT matrix had a minimum's inertia.
        error: the scaled KKT error at the returned point [-].
        saddle: negative eigenvalues of the KKT matrix at the returned point beyond one per
            row (0 at a local minimum; a KKT point with more is a saddle or a maximum,
            which Newton's method reaches as readily as a minimum; None: not checked, the
            point had not met the tolerances).
    """

    w: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    iterations: int
    converged: bool
    error: float
    saddle: int | None = None


class InteriorPoint:
    """The interior-point iterations for one NLP and one pattern of bounds (module notes).

    Args:
        nlp: casadi NLP ``{x, p, f, g}`` (MX or SX; expanded to SX).
        lbg: lower row bounds; rows with ``lbg == ubg`` are equalities, the others get a
            slack.
        ubg: upper row bounds.
        lbx: lower variable bounds (which are finite, and which variables are fixed,
            is the pattern this instance is for).
        ubx: upper variable bounds.
        settings: the path's settings.
        feas_tol: the largest row violation of a converged point.

    Raises:
        InteriorError: an NLP that cannot be expanded to SX (external functions).
    """

    def __init__(self, nlp: dict, lbg, ubg, lbx, ubx, settings: Interior, feas_tol: float):
        self.settings, self.feas_tol = settings, float(feas_tol)
        try:
            fg = ca.Function("fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]]).expand()
        except RuntimeError as exc:
            msg = f"the interior-point path expands the NLP to SX, which failed: {str(exc)[:200]}"
            raise InteriorError(msg) from exc
        self.fg = fg
        lbg, ubg = np.asarray(lbg, dtype=float), np.asarray(ubg, dtype=float)
        eq = lbg == ubg
        self.iE, self.iI = np.where(eq)[0], np.where(~eq)[0]
        self.nw = nlp["x"].numel()
        xl0 = np.concatenate([lbx, lbg[self.iI]])
        xu0 = np.concatenate([ubx, ubg[self.iI]])
        self.fixed = _fixed(xl0, xu0)
        self.iL = np.where(np.isfinite(xl0) & ~self.fixed)[0]
        self.iU = np.where(np.isfinite(xu0) & ~self.fixed)[0]
        self._build(fg, nlp["p"].numel(), lbg[eq])

    @staticmethod
    def pattern(lbg, ubg, lbx, ubx) -> bytes:
        """The key of the bounds pattern an instance is built for."""
        lbg, ubg = np.asarray(lbg), np.asarray(ubg)
        iI = lbg != ubg
        xl0, xu0 = np.concatenate([lbx, lbg[iI]]), np.concatenate([ubx, ubg[iI]])
        parts = (lbg == ubg, np.isfinite(xl0), np.isfinite(xu0), _fixed(xl0, xu0))
        return b"".join(np.packbits(p).tobytes() for p in parts)

    def _build(self, fg: ca.Function, n_p: int, rhs_eq: np.ndarray) -> None:
        iE, iI, iL, iU = (v.tolist() for v in (self.iE, self.iI, self.iL, self.iU))
        w, p = ca.SX.sym("w", self.nw), ca.SX.sym("p", n_p)
        s = ca.SX.sym("s", len(iI))
        f, g = fg(w, p)
        x = ca.vertcat(w, s)
        rows = ([g[iE] - ca.DM(rhs_eq)] if iE else []) + ([g[iI] - s] if iI else [])
        c = ca.vertcat(*rows) if rows else ca.SX(0, 1)
        nx, m = x.numel(), c.numel()
        self.nx, self.m = nx, m
        lam = ca.SX.sym("lam", m)
        zl, zu = ca.SX.sym("zl", len(iL)), ca.SX.sym("zu", len(iU))
        xl, xu = ca.SX.sym("xl", len(iL)), ca.SX.sym("xu", len(iU))
        mu = ca.SX.sym("mu")
        lag = f + ca.dot(lam, c)
        keep = ca.DM(np.where(self.fixed, 0.0, 1.0))
        grad_lag = ca.gradient(lag, x)
        # the Hessian as the Jacobian of that gradient: one reverse sweep serves both
        hess = ca.jacobian(grad_lag, x, {"symmetric": True})
        grad = grad_lag * keep  # a fixed variable's row is the identity
        jac = ca.jacobian(c, x)
        dl, du = x[iL] - xl, xu - x[iU]
        sig = ca.SX(ca.DM(np.where(self.fixed, 1e14, 0.0)))
        sig[iL] = sig[iL] + zl / dl
        sig[iU] = sig[iU] + zu / du
        kkt = ca.blockcat([[hess + ca.diag(sig + 1e-8), jac.T],
                           [jac, -1e-8 * mu**0.25 * ca.DM.eye(m)]])  # fmt: skip
        gz = ca.SX(grad)
        gz[iL] = gz[iL] - zl
        gz[iU] = gz[iU] + zu
        n = len(iL) + len(iU)
        sd = ca.fmax(100.0, (ca.sum1(ca.fabs(lam)) + ca.sum1(zl) + ca.sum1(zu)) / max(m + n, 1))
        sd = sd / 100.0
        dual, prim = ca.mmax(ca.fabs(gz)) / sd, ca.mmax(ca.fabs(c))
        compl = ca.fmax(ca.mmax(dl * zl), ca.mmax(du * zu)) / sd
        err = ca.fmax(ca.fmax(dual, prim), compl)
        err_mu = ca.fmax(
            ca.fmax(dual, prim),
            ca.fmax(ca.mmax(ca.fabs(dl * zl - mu)), ca.mmax(ca.fabs(du * zu - mu))) / sd,
        )
        ins = [x, p, lam, zl, zu, xl, xu, mu]
        cse = {"cse": True}  # common subexpressions evaluated once (36k operations, not 48k)
        point = ca.Function("interior_point", ins,
                            [kkt, grad, c, err, err_mu, prim, dl, du, grad_lag], cse)  # fmt: skip
        self.point = point  # also the evaluation of a point the iterations stepped to last
        self.kkt_sparsity = kkt.sparsity()
        self.run = self._fold(point)
        self.compiled: Compiled | None = None
        self.native = False  # whether self.run is the compiled one
        if self.settings.interior_compile:  # the same graph, compiled in a thread
            self.compiled = Compiled(point, self._fold)
        self._inertia = ca.Linsol("interior_inertia", "ldl", self.kkt_sparsity)
        self._analysed = False

    def saddle(self, k: ca.DM) -> int:
        """Negative eigenvalues of a KKT matrix ``k`` beyond one per row (0: a minimum).

        The KKT matrix's inertia (casadi's ``ldl``) is (``nx``, ``m``) exactly when the
        Hessian of the Lagrangian, with the barrier terms of the active bounds, is positive
        definite on the rows' null space: the second-order test of a minimum.
        """
        with contextlib.redirect_stderr(io.StringIO()):
            if not self._analysed:  # the pattern is the instance's: analysed once
                self._inertia.sfact(k)
                self._analysed = True
            self._inertia.nfact(k)
            return int(self._inertia.neig(k)) - self.m

    def iterations(self) -> ca.Function:
        """The folded iterations to call now: the compiled ones once they are ready."""
        job = self.compiled
        if job is not None and job.ready():
            self.compiled = None
            if job.result is not None:
                self.run, self.native = job.result, True
            else:
                warnings.warn(f"interior_compile: {job.error}; the iterations stay on casadi's "
                              "virtual machine", stacklevel=3)  # fmt: skip
        return self.run

    def wait_compiled(self) -> None:
        """Wait until the compiled iterations are ready (no-op without ``interior_compile``)."""
        if self.compiled is not None:
            self.compiled.wait()
            self.iterations()

    def _fold(self, point: ca.Function) -> ca.Function:
        """``interior_per_call`` iterations as one Function; a converged iterate is held.

        Each iteration is a conditional (casadi's Switch): once an iterate has converged or a
        step broke down, the remaining iterations of the call only copy the state, so a call
        costs the iterations it takes (not ``interior_per_call``). The state carries the last
        evaluated iterate's KKT error, row violation, Lagrangian gradient and KKT matrix: at a
        converged iterate, those of the point returned.
        """
        st, iL, iU = self.settings, self.iL.tolist(), self.iU.tolist()
        tol = st.interior_tol
        x, p, lam = (
            ca.MX.sym("x", self.nx),
            ca.MX.sym("p", point.size1_in(1)),
            ca.MX.sym("lam", self.m),
        )
        zl, zu = ca.MX.sym("zl", len(iL)), ca.MX.sym("zu", len(iU))
        xl, xu = ca.MX.sym("xl", len(iL)), ca.MX.sym("xu", len(iU))
        mu, flag = ca.MX.sym("mu"), ca.MX.sym("flag")
        seen = [ca.MX.sym("err"), ca.MX.sym("prim"), ca.MX.sym("grad_lag", self.nx),
                ca.MX.sym("kkt", self.kkt_sparsity)]  # fmt: skip
        free = ca.DM((~self.fixed).astype(float))
        kkt, grad, c, err, err_mu, prim, dl, du, grad_lag = point(x, p, lam, zl, zu, xl, xu, mu)
        ok = ca.logic_and(err <= tol, prim <= self.feas_tol)
        mu1 = ca.if_else(err_mu <= 10 * mu, ca.fmax(tol / 10, ca.fmin(0.2 * mu, mu**1.5)), mu)
        bar = ca.MX.zeros(self.nx)
        bar[iL] = bar[iL] - mu1 / dl
        bar[iU] = bar[iU] + mu1 / du
        step = ca.solve(kkt, -ca.vertcat(grad + bar * free, c), "ldl")
        dx, dlam = step[: self.nx], step[self.nx :]
        dzl = (mu1 - zl * dl - zl * dx[iL]) / dl
        dzu = (mu1 - zu * du + zu * dx[iU]) / du
        tau = ca.fmax(0.99, 1 - mu1)
        ap = ca.fmin(_boundary(dl, dx[iL], tau), _boundary(du, -dx[iU], tau))
        ad = ca.fmin(_boundary(zl, dzl, tau), _boundary(zu, dzu, tau))
        total = ca.sum1(dx) + ca.sum1(dlam) + ca.sum1(dzl) + ca.sum1(dzu) + ap + ad
        broke = ca.logic_or(total != total, ca.fabs(total) > 1e200)  # NaN or overflow
        # 0: iterating; 1: converged at this iterate; 2: the step broke down (kept out)
        new_flag = ca.if_else(ok, 1, ca.if_else(broke, 2, 0))
        go = new_flag == 0
        ins = [x, lam, zl, zu, mu, flag, *seen, p, xl, xu]
        take = ca.Function("interior_iteration", ins,
                           [x + go * ap * dx, lam + go * ap * dlam, zl + go * ad * dzl,
                            zu + go * ad * dzu, ca.if_else(go, mu1, mu), new_flag,
                            err, prim, grad_lag, kkt])  # fmt: skip
        hold = ca.Function("interior_hold", ins, [x, lam, zl, zu, mu, flag, *seen])
        iteration = ca.Function.if_else("interior_step", take, hold)
        state, flags = [x, lam, zl, zu, mu, flag, *seen], []
        for _ in range(st.interior_per_call):
            state = list(iteration(state[5] == 0, *state, p, xl, xu))
            flags.append(state[5])
        return ca.Function("interior_run", ins, [*state, ca.vertcat(*flags)])

    def solve(self, w0, lbx, ubx, pv, lbg, ubg, lam_g0=None, lam_x0=None,
              mu_init: float | None = None) -> InteriorResult:  # fmt: skip
        """Iterate from ``w0`` (multipliers ``lam_g0``/``lam_x0`` if given, casadi's signs).

        Args:
            w0: the warm start (the transcription's decision vector).
            lbx: lower variable bounds, of this instance's pattern.
            ubx: upper variable bounds.
            pv: NLP parameter values.
            lbg: lower row bounds (the equality rows' values are this instance's).
            ubg: upper row bounds.
            lam_g0: warm constraint multipliers.
            lam_x0: warm bound multipliers.
            mu_init: the initial barrier parameter (None: ``interior_mu_init``) [-].
        """
        st, iI, iL, iU, nw = self.settings, self.iI, self.iL, self.iU, self.nw
        g0 = np.array(self.fg(w0, pv)[1]).ravel()
        x = np.concatenate([w0, g0[iI]])
        xl0, xu0 = np.concatenate([lbx, lbg[iI]]), np.concatenate([ubx, ubg[iI]])
        x[self.fixed] = xl0[self.fixed]
        # Ipopt's relaxation of the bounds (bound_relax_factor 1e-8), then the warm push
        xl = xl0[iL] - 1e-8 * np.maximum(1.0, np.abs(xl0[iL]))
        xu = xu0[iU] + 1e-8 * np.maximum(1.0, np.abs(xu0[iU]))
        push = st.interior_bound_push
        x[iL] = np.maximum(x[iL], xl + push * np.maximum(1.0, np.abs(xl)))
        x[iU] = np.minimum(x[iU], xu - push * np.maximum(1.0, np.abs(xu)))
        lam, zx = np.zeros(self.m), np.zeros(self.nx)
        if lam_g0 is not None:
            lam = np.concatenate([lam_g0[self.iE], lam_g0[iI]])
            zx[nw:] = lam_g0[iI]  # an inequality row's multiplier sits on its slack's bound
        if lam_x0 is not None:
            zx[:nw] = lam_x0
        mu = st.interior_mu_init if mu_init is None else float(mu_init)
        zl = np.maximum(np.maximum(-zx[iL], 0.0), mu / (x[iL] - xl))
        zu = np.maximum(np.maximum(zx[iU], 0.0), mu / (xu - x[iU]))
        seen = (0.0, 0.0, np.zeros(self.nx), ca.DM(self.kkt_sparsity, 0.0))
        state, its, singular, run = (x, lam, zl, zu, mu, 0.0, *seen), 0, False, self.iterations()
        for _ in range(st.calls()):
            with contextlib.redirect_stderr(io.StringIO()) as said:  # casadi warns there
                *state, flags = run(*state, pv, xl, xu)
            its += int(np.sum(np.array(flags).ravel() == 0))
            singular = _LDL_ZERO in said.getvalue()
            sys.stderr.write(_LDL_WARNING.sub("", said.getvalue()))
            if float(state[5]) or singular:
                break
        x, lam, zl, zu = (np.array(v).ravel() for v in state[:4])
        if float(state[5]) == 1:  # converged at an iterate: its error, gradient and KKT matrix
            err, prim, grad, kkt = state[6:10]
        else:  # the last step of the last call may have converged: evaluated once more
            kkt, _, _, err, _, prim, _, _, grad = self.point(x, pv, lam, zl, zu, xl, xu, state[4])
        err, prim = float(err), float(prim)
        finite = bool(np.all(np.isfinite(x)) and np.isfinite(err)) and not singular
        done = finite and err <= st.interior_tol and prim <= self.feas_tol
        saddle = self.saddle(kkt) if done else None
        lam_x = self._lam_x(zl, zu)
        fixed = self.fixed[:nw]
        lam_x[fixed] = -np.array(grad).ravel()[:nw][fixed]  # stationarity at a fixed variable
        return InteriorResult(x[:nw], self._lam_g(lam, lbg.size), lam_x, its,
                              done and saddle == 0, err, saddle)  # fmt: skip

    def _lam_g(self, lam: np.ndarray, m: int) -> np.ndarray:
        out = np.zeros(m)
        out[self.iE], out[self.iI] = lam[: self.iE.size], lam[self.iE.size :]
        return out

    def _lam_x(self, zl: np.ndarray, zu: np.ndarray) -> np.ndarray:
        z = np.zeros(self.nx)
        z[self.iL] -= zl
        z[self.iU] += zu
        return z[: self.nw]


def _fixed(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Variables whose bounds coincide (to 1e-12 relative)."""
    both = np.isfinite(lo) & np.isfinite(hi)
    return both & (np.abs(np.where(both, hi - lo, 1.0)) <= 1e-12 * np.maximum(1.0, np.abs(lo)))


def _boundary(v, dv, tau):
    """The fraction-to-the-boundary step: the largest a <= 1 with v + a·dv >= (1 - tau)·v."""
    ratio = ca.if_else(dv < 0, -tau * v / ca.fmin(dv, -1e-300), 1.0)
    return ca.fmin(1.0, ca.mmin(ca.vertcat(ratio, 1.0)))


__all__ = ["Interior", "InteriorError", "InteriorPoint", "InteriorResult"]
