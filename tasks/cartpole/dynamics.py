"""Cart-pole equations of motion, written once for casadi and numpy (planner, data, estimation)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class CartPoleParams:
    """Cart-pole numbers (θ = 0 hangs down, θ = π upright; the tip at x + l sin θ).

    ``tasks.cartpole.load_model`` reads them from the MJCF (``models/cartpole/*.xml``); there
    are no defaults, so that no second copy of the numbers exists.

    Attributes:
        mc: cart mass [kg].
        mp: pole mass [kg].
        l: pole length, pivot to tip [m].
        lc: pivot to pole centre of mass [m] (None: l, a point mass at the tip).
        I: pole inertia about its centre of mass [kg·m²] (0: point mass).
        u_max: bound on the horizontal force on the cart [N].
        x_max: bound on the cart position [m] (a planning choice, not in the MJCF).
        g: gravity [m/s²].
    """

    mc: float
    mp: float
    l: float  # noqa: E741
    lc: float | None
    I: float  # noqa: E741
    u_max: float
    x_max: float
    g: float

    @property
    def com(self) -> float:
        """Pivot to centre of mass [m]."""
        return self.l if self.lc is None else self.lc


@dataclass(frozen=True)
class SoftWalls:
    """Walls at x = ±d acting on the pole tip as one-sided springs of stiffness k [N/m]."""

    d: float
    k: float


def _is_casadi(*args) -> bool:
    return any(isinstance(a, ca.SX | ca.MX | ca.DM) for a in args)


def mass_matrix_rhs(q, v, u, par, mc=None, mp=None):
    """M(q) and rhs with ``M v̇ = rhs`` for q = (x [m], θ [rad]), v = (ẋ, θ̇).

    Works on casadi symbols (a casadi matrix and column) and on numpy values (arrays).

    Args:
        q: configuration (2,).
        v: velocity (2,).
        u: horizontal force on the cart [N].
        par: numbers with ``mc, mp, com, I, g`` (:class:`CartPoleParams`).
        mc: cart mass overriding ``par.mc`` (e.g. a symbol to estimate) [kg].
        mp: pole mass overriding ``par.mp`` [kg].
    """
    mc = par.mc if mc is None else mc
    mp = par.mp if mp is None else mp
    lc = par.com
    if _is_casadi(q, v, u, mc, mp):
        c, s = ca.cos(q[1]), ca.sin(q[1])
        M = ca.vertcat(
            ca.horzcat(mc + mp, mp * lc * c), ca.horzcat(mp * lc * c, mp * lc**2 + par.I)
        )
        rhs = ca.vertcat(u + mp * lc * s * v[1] ** 2, -mp * par.g * lc * s)
        return M, rhs
    c, s = np.cos(q[1]), np.sin(q[1])
    M = np.array([[mc + mp, mp * lc * c], [mp * lc * c, mp * lc**2 + par.I]])
    rhs = np.array([u + mp * lc * s * v[1] ** 2, -mp * par.g * lc * s])
    return M, rhs


def tip_x(q, par):
    """Horizontal position of the pole tip [m] (casadi or numpy; numpy q may be (..., 2))."""
    if _is_casadi(q):
        return q[0] + par.l * ca.sin(q[1])
    q = np.asarray(q, float)
    return q[..., 0] + par.l * np.sin(q[..., 1])


def wall_terms(q, lam, par, walls):
    """Wall gaps (right, left) [m] and the generalised force Jᵀ F [N, N·m] of wall forces lam.

    Args:
        q: configuration (2,).
        lam: wall forces (right, left) [N] ≥ 0, pushing the tip back inside.
        par: numbers with ``l``.
        walls: numbers with ``d`` (:class:`SoftWalls`).
    """
    xt = tip_x(q, par)
    if _is_casadi(q, lam):
        gap = ca.vertcat(walls.d - xt, xt + walls.d)
        J = ca.horzcat(1, par.l * ca.cos(q[1]))  # d tip_x / dq
        return gap, J.T * (lam[1] - lam[0])
    gap = np.array([walls.d - xt, xt + walls.d])
    return gap, np.array([1.0, par.l * np.cos(q[1])]) * (lam[1] - lam[0])


def wall_forces(q, par, walls) -> np.ndarray:
    """Exact wall forces ``(λ_right, λ_left)`` [N] of configurations q (..., 2) (numpy).

    For one soft wall, ``0 ≤ λ ⊥ gap + λ/k ≥ 0`` has the unique solution ``λ = k max(0, −gap)``;
    the right gap is ``d − tip``, the left ``d + tip``.
    """
    tip = tip_x(q, par)
    gaps = np.stack([walls.d - tip, walls.d + tip], axis=-1)
    return walls.k * np.maximum(0.0, -gaps)
