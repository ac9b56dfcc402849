"""One grid interval of a phase as a casadi Function: implicit Euler or Radau IIA (3 points)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from toolkit.complementarity import pair_sides
from toolkit.errors import ProblemError
from toolkit.layout import RADAU_TAU, Transcribed
from toolkit.phase import Phase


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
"""Radau IIA differentiation matrix (3, 4) on [0, 1] and quadrature weights (3,)."""


def point_function(tr: Transcribed, ph: Phase) -> ca.Function:
    """F(xdot, x, y, u, p, c, s, T, t) -> (dyn, eq, path, a, b, cost) at one point of a phase.

    Raises:
        ProblemError: an expression of the phase uses a symbol local to another phase.
    """
    pr, s = tr.problem, tr.sym
    y = pr.vector("algebraic", ph)
    dyn = ca.vertcat(*ph.dae_rows) if ph.dae_rows else ca.SX(0, 1)
    eq = ca.vertcat(*ph.equations) if ph.equations else ca.SX(0, 1)
    path = ca.vertcat(*[c[0] for c in ph.constraints]) if ph.constraints else ca.SX(0, 1)
    a, b = pair_sides(ph.pairs, tr.layout.rows[f"algebraic:{ph.name}"], y)
    cost = ca.sum1(ca.vertcat(*ph.costs)) if ph.costs else ca.SX(0)
    ins = [s["xdot"], s["x"], y, s["u"], s["p"], s["c"], s["s"], s["T"], s["t"]]
    try:
        return ca.Function(f"point_{ph.name}", ins, [dyn, eq, path, a, b, cost])
    except RuntimeError as exc:
        raise ProblemError(
            f"phase '{ph.name}': expression uses a symbol of another phase "
            f"({str(exc).splitlines()[0][:200]})"
        ) from exc


def step_function(tr: Transcribed, ph: Phase, idx: int) -> ca.Function:
    """One grid interval of phase ``idx`` as an SX Function (inlined point evaluations).

    Inputs ``(x0, x1, xc, y, u, p, c, s0, s1, T, t0)``: the interval's end nodes, the inner
    Radau states (empty for implicit Euler), algebraic values, controls, parameters,
    constants, signals at both ends, all phase durations [s] and the start time [s]. Outputs
    ``(h·dyn, eq, path, a, b, cost)`` with the cost integrated over the interval.
    """
    F = point_function(tr, ph)
    nx, ny = tr.nx, tr.problem.size("algebraic", ph)
    x0, x1 = ca.SX.sym("x0", nx), ca.SX.sym("x1", nx)
    u, p, c = ca.SX.sym("u", tr.nu), ca.SX.sym("p", tr.np_), ca.SX.sym("c", tr.nc)
    s0, s1 = ca.SX.sym("s0", tr.ns), ca.SX.sym("s1", tr.ns)
    T, t0 = ca.SX.sym("T", len(tr.problem.phases)), ca.SX.sym("t0")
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
