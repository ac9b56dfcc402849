"""Cart-pole swing-up (fixed and minimum time) and cart-pole with soft walls on the pole tip."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.problem import Problem

G = 9.81


@dataclass(frozen=True)
class CartPoleParams:
    """Cart-pole constants (θ = 0 hangs down, θ = π upright).

    Attributes:
        mc: cart mass [kg].
        mp: pole mass [kg].
        l: pole length, pivot to tip [m].
        lc: pivot to pole centre of mass [m] (None: l, a point mass at the tip).
        I: pole inertia about its centre of mass [kg·m²] (0: point mass).
        u_max: bound on the horizontal force on the cart [N].
        x_max: bound on the cart position [m].
    """

    mc: float = 1.0
    mp: float = 1.0
    l: float = 0.75  # noqa: E741
    lc: float | None = None
    I: float = 0.0  # noqa: E741
    u_max: float = 20.0
    x_max: float = 2.0

    @property
    def com(self) -> float:
        """Pivot to centre of mass [m]."""
        return self.l if self.lc is None else self.lc


@dataclass(frozen=True)
class SoftWalls:
    """Walls at x = ±d acting on the pole tip as one-sided springs of stiffness k [N/m]."""

    d: float
    k: float


#: Constant sets of the LCS literature (REFERENCE.md): (pole/cart params, walls, dt [s]).
#: The cart travel is bounded by the walls (lcs) or by 2d (light: with |x| <= d the
#: swing-up between walls 0.15 m away is infeasible).
WALL_SETS = {
    "lcs": (
        CartPoleParams(mc=0.978, mp=0.411, l=0.6, lc=0.4267, u_max=20.0, x_max=0.35),
        SoftWalls(d=0.35, k=100.0),
        0.033,
    ),
    "light": (
        CartPoleParams(mc=1.0, mp=0.1, l=0.5, u_max=20.0, x_max=0.3),
        SoftWalls(d=0.15, k=10.0),
        0.033,
    ),
}


def mass_matrix_rhs(q, v, u, par: CartPoleParams, mc=None, mp=None):
    """M(q) and rhs with M v̇ = rhs for q = (x, θ); masses may be symbols (estimation)."""
    mc = par.mc if mc is None else mc
    mp = par.mp if mp is None else mp
    lc = par.com
    c, s = ca.cos(q[1]), ca.sin(q[1])
    M = ca.vertcat(ca.horzcat(mc + mp, mp * lc * c), ca.horzcat(mp * lc * c, mp * lc**2 + par.I))
    rhs = ca.vertcat(u + mp * lc * s * v[1] ** 2, -mp * G * lc * s)
    return M, rhs


def tip_x(q, par: CartPoleParams):
    """Horizontal position of the pole tip [m]."""
    return q[0] + par.l * ca.sin(q[1])


def wall_terms(q, lam, par: CartPoleParams, walls: SoftWalls):
    """Wall gaps (right, left) [m] and the generalised force Jᵀ F of the wall forces lam."""
    xt = tip_x(q, par)
    gap = ca.vertcat(walls.d - xt, xt + walls.d)
    J = ca.horzcat(1, par.l * ca.cos(q[1]))  # d tip_x / dq
    Q = J.T * (lam[1] - lam[0])
    return gap, Q


def _base(name, par: CartPoleParams):
    prob = Problem(name)
    q = prob.state("q", 2, lb=[-par.x_max, -np.inf], ub=[par.x_max, np.inf], initial=[0.0, 0.0])
    v = prob.state("v", 2, initial=[0.0, 0.0])
    u = prob.control("u", 1, lb=-par.u_max, ub=par.u_max)
    return prob, q, v, u


def swing_up(
    N: int = 100,
    dt: float = 0.033,
    params: CartPoleParams | None = None,
    scheme: str = "implicit_euler",
    horizon_constant: bool = False,
) -> Problem:
    """Swing up from (0, 0) to (0, π) at rest in N·dt seconds, minimising ∫u² dt.

    With ``horizon_constant`` the duration is the constant "H" (default N·dt), which a
    receding-horizon controller can shrink between solves without rebuilding.
    """
    par = params or CartPoleParams()
    prob, q, v, u = _base("cartpole_swing_up", par)
    M, rhs = mass_matrix_rhs(q, v, u, par)
    duration = prob.constant("H", 1, value=N * dt) if horizon_constant else N * dt
    ph = prob.phase("swing", N=N, duration=duration, scheme=scheme)
    ph.ode(q, v)
    ph.dae(M @ prob.der(v) - rhs)
    ph.running_cost(u**2)
    prob.final_state(q, [0.0, np.pi])
    prob.final_state(v, [0.0, 0.0])
    return prob


def swing_up_min_time(
    N: int = 100,
    params: CartPoleParams | None = None,
    t_bounds: tuple[float, float] = (0.3, 10.0),
    effort_weight: float = 1e-3,
) -> Problem:
    """Minimum-time swing-up: objective T + ε ∫u² dt with the duration free."""
    par = params or CartPoleParams()
    prob, q, v, u = _base("cartpole_min_time", par)
    M, rhs = mass_matrix_rhs(q, v, u, par)
    ph = prob.phase("swing", N=N, duration=t_bounds, duration_guess=3.3)
    ph.ode(q, v)
    ph.dae(M @ prob.der(v) - rhs)
    ph.running_cost(effort_weight * u**2)
    prob.terminal_cost(ph.T)
    prob.final_state(q, [0.0, np.pi])
    prob.final_state(v, [0.0, 0.0])
    return prob


def soft_walls(constants: str = "lcs", N: int = 100, dt: float | None = None) -> Problem:
    """Swing-up between soft walls that act on the pole tip.

    Complementarity per wall: ``0 <= λ ⊥ s >= 0`` with ``s = gap + λ/k`` (one-sided spring:
    λ = k · penetration when the tip is past the wall, 0 otherwise).

    Args:
        constants: "lcs" (mp 0.411, mc 0.978, l 0.6, lc 0.4267, d 0.35, k 100) or
            "light" (mp 0.1, mc 1.0, l 0.5, d 0.15, k 10).
        N: number of intervals.
        dt: step [s] (default: the set's dt, 0.033).
    """
    if constants not in WALL_SETS:
        raise KeyError(f"unknown constant set {constants!r}; choose from {sorted(WALL_SETS)}")
    par, walls, dt0 = WALL_SETS[constants]
    dt = dt0 if dt is None else dt
    prob, q, v, u = _base(f"cartpole_soft_walls_{constants}", par)
    lam = prob.algebraic("lam", 2, lb=0.0, ub=np.inf)  # right, left wall force [N]
    s = prob.algebraic("s", 2, lb=0.0, ub=np.inf)  # gap + λ/k [m]
    M, rhs = mass_matrix_rhs(q, v, u, par)
    gap, Q = wall_terms(q, lam, par, walls)
    ph = prob.phase("swing", N=N, duration=N * dt)
    ph.ode(q, v)
    ph.dae(M @ prob.der(v) - rhs - Q)
    ph.equation(s - gap - lam / walls.k)
    ph.complementarity(("lam", "lower"), ("s", "lower"))
    ph.running_cost(u**2)
    prob.final_state(q, [0.0, np.pi])
    prob.final_state(v, [0.0, 0.0])
    return prob
