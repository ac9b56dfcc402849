"""Time-varying linear feedback (TVLQR) around a nominal plan from the step linearisation."""

from __future__ import annotations

import casadi as ca
import numpy as np

from toolkit.errors import ProblemError
from toolkit.plan import Plan
from toolkit.solve import Solver


class LinearFeedback:
    """u = u_nom(k) − K_k (x − x_nom(k)): a tracking controller with no online solves.

    The implicit-Euler step of every interval, ``G(x_k, x_{k+1}, y_k, u_k) = 0`` (dynamics and
    algebraic equations), is linearised at the nominal plan with the contact mode frozen: for
    every complementarity pair the side that vanishes at the nominal is held at zero, and
    algebraic entries sitting on a bound stay there. Solving the linearised step for
    ``(x_{k+1}, y_k)`` (least squares where the system is not square) gives ``x_{k+1} ≈ A_k x_k
    + B_k u_k``; a backward Riccati recursion gives the gains.

    Args:
        solver: the Solver the nominal plan came from (its phases must use implicit Euler).
        plan: the nominal plan.
        Q: state weight (nx,) diagonal or (nx, nx).
        R: control weight (nu,) diagonal or (nu, nu).
        Qf: terminal state weight (default: Q).
        active_tol: a pair side below this value counts as zero.
    """

    def __init__(self, solver: Solver, plan: Plan, Q, R, Qf=None, active_tol: float = 1e-5):
        tr = solver.tr
        if plan.signature != solver.signature:
            raise ProblemError("the nominal plan does not belong to this solver's problem")
        if any(ph.scheme != "implicit_euler" for ph in tr.problem.phases):
            raise ProblemError("linear feedback needs implicit-Euler phases")
        nx, nu = tr.nx, tr.nu
        if nu == 0:
            raise ProblemError("linear feedback needs controls")
        self.Q = _weight(Q, nx, "Q")
        self.R = _weight(R, nu, "R")
        self.Qf = self.Q if Qf is None else _weight(Qf, nx, "Qf")
        self.plan = plan
        self.t_nodes = plan.t()
        self.x_nom = _stack(plan, tr.problem.names("state"), plan.x)
        self.u_nom = _stack(plan, tr.problem.names("control"), plan.u)
        pr = tr.problem
        self.u_lb, self.u_ub = pr.bounds("control")
        self.control_names = pr.names("control")
        self.control_sizes = [pr.blocks[n].size for n in self.control_names]
        self.A, self.B = self._linearise(solver, plan, active_tol)
        self.K = self._riccati()

    def _linearise(self, solver: Solver, plan: Plan, tol: float):
        tr = solver.tr
        w = np.asarray(plan.w, dtype=float)
        pv = tr.parameters({}, _zero_signals(tr))
        As, Bs = [], []
        P = tr.layout.segment("", "P").read(w)[:, 0]
        C = pv[tr.p_index["c"]]
        T = np.array([plan.durations[ph.name] for ph in tr.problem.phases])
        t_start = 0.0
        for idx, ph in enumerate(tr.problem.phases):
            step = tr.step_function(ph, idx)
            x0, x1, xc, y, u, p, c, s0, s1, Ts, t0 = step.sx_in()
            dyn, eq, _, a, b, _ = step(x0, x1, xc, y, u, p, c, s0, s1, Ts, t0)
            G = ca.vertcat(dyn, eq)
            z = ca.vertcat(x1, y)
            jac = ca.Function(
                "lin",
                [x0, x1, y, u, p, c, s0, s1, Ts, t0],
                [
                    G,
                    ca.jacobian(G, x0),
                    ca.jacobian(G, z),
                    ca.jacobian(G, u),
                    a,
                    b,
                    ca.jacobian(a, z),
                    ca.jacobian(b, z),
                ],
            )
            X = tr.layout.state_nodes(w, ph.name)
            Y = tr.layout.segment(ph.name, "Y").read(w)
            U = tr.layout.segment(ph.name, "U").read(w)
            ylb, yub = tr.problem.bounds("algebraic", ph)
            h = T[idx] / ph.N
            zs = np.zeros(tr.ns)
            for k in range(ph.N):
                out = jac(X[:, k], X[:, k + 1], Y[:, k], U[:, k], P, C, zs, zs, T, t_start + k * h)
                _, Gx, Gz, Gu, av, bv, Ja, Jb = (np.array(o) for o in out)
                rows = [Gz]
                av, bv = av.ravel(), bv.ravel()
                for i in range(av.size):
                    if av[i] <= tol:
                        rows.append(Ja[i : i + 1])
                    if bv[i] <= tol:
                        rows.append(Jb[i : i + 1])
                yk = Y[:, k]
                for i in range(yk.size):
                    if yk[i] - ylb[i] <= tol or yub[i] - yk[i] <= tol:
                        e = np.zeros((1, Gz.shape[1]))
                        e[0, tr.nx + i] = 1.0
                        rows.append(e)
                M = np.vstack(rows)
                nrow_extra = M.shape[0] - Gz.shape[0]
                rhs_x = np.vstack([Gx, np.zeros((nrow_extra, tr.nx))])
                rhs_u = np.vstack([Gu, np.zeros((nrow_extra, tr.nu))])
                Mp = np.linalg.pinv(M)
                As.append(-(Mp @ rhs_x)[: tr.nx])
                Bs.append(-(Mp @ rhs_u)[: tr.nx])
            t_start += T[idx]
        return As, Bs

    def _riccati(self) -> list[np.ndarray]:
        P = self.Qf
        K = [None] * len(self.A)
        for k in reversed(range(len(self.A))):
            A, B = self.A[k], self.B[k]
            S = self.R + B.T @ P @ B
            K[k] = np.linalg.solve(S, B.T @ P @ A)
            P = self.Q + A.T @ P @ (A - B @ K[k])
            P = 0.5 * (P + P.T)
        return K

    def control(self, t: float, x) -> dict[str, np.ndarray]:
        """Feedback controls at time t [s] for the measured stacked state x (nx,)."""
        x = np.asarray(x, dtype=float).reshape(-1)
        k = int(np.searchsorted(self.t_nodes, t, side="right")) - 1
        k = min(max(k, 0), len(self.K) - 1)
        u = self.u_nom[k] - self.K[k] @ (x - self.x_nom[k])
        u = np.clip(u, self.u_lb, self.u_ub)
        out, i = {}, 0
        for n, sz in zip(self.control_names, self.control_sizes, strict=True):
            out[n] = u[i : i + sz]
            i += sz
        return out


def _weight(W, n: int, name: str) -> np.ndarray:
    W = np.asarray(W, dtype=float)
    if W.ndim == 1 and W.size == n:
        return np.diag(W)
    if W.ndim == 0:
        return float(W) * np.eye(n)
    if W.shape != (n, n):
        raise ProblemError(f"{name}: expected ({n},) or ({n}, {n}), got {W.shape}")
    return W


def _stack(plan: Plan, names: list[str], getter) -> np.ndarray:
    return np.hstack([getter(n) for n in names])


def _zero_signals(tr) -> dict:
    out = {}
    for n in tr.problem.names("signal"):
        sz = tr.problem.blocks[n].size
        if len(tr.problem.phases) == 1:
            out[n] = np.zeros((tr.problem.phases[0].N + 1, sz))
        else:
            out[n] = {ph.name: np.zeros((ph.N + 1, sz)) for ph in tr.problem.phases}
    return out
