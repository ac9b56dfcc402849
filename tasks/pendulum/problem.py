"""Pendulum swing-up, pendulum against soft walls, and minimum-time swing-up."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.problem import Problem

G = 9.81


@dataclass(frozen=True)
class PendulumParams:
    """Pendulum constants (θ = 0 hangs down, θ = π is upright).

    Attributes:
        m: point mass at the tip [kg].
        l: length [m].
        damping: viscous joint damping [N·m·s/rad].
        u_max: torque bound [N·m].
    """

    m: float = 1.0
    l: float = 1.0
    damping: float = 0.01
    u_max: float = 10.0


def _pendulum(prob: Problem, par: PendulumParams, theta0: float):
    th = prob.state("theta", 1, initial=theta0)
    om = prob.state("omega", 1, initial=0.0)
    u = prob.control("u", 1, lb=-par.u_max, ub=par.u_max)
    return th, om, u


def _inertia_residual(prob, th, om, u, par: PendulumParams, extra_torque=0.0):
    """Implicit row m l² ω̇ + b ω + m g l sin θ − u − τ_ext = 0."""
    return (
        par.m * par.l**2 * prob.der(om)
        + par.damping * om
        + par.m * G * par.l * ca.sin(th)
        - u
        - extra_torque
    )


def swing_up(N: int = 150, dt: float = 0.05, params: PendulumParams | None = None) -> Problem:
    """Swing up from hanging (0, 0) to upright (π, 0) in N·dt seconds, minimising ∫u² dt."""
    par = params or PendulumParams()
    prob = Problem("pendulum_swing_up")
    th, om, u = _pendulum(prob, par, 0.0)
    ph = prob.phase("swing", N=N, duration=N * dt)
    ph.ode(th, om)
    ph.dae(_inertia_residual(prob, th, om, u, par))
    ph.running_cost(u**2)
    prob.final_state(th, np.pi)
    prob.final_state(om, 0.0)
    return prob


def swing_up_min_time(
    N: int = 100,
    params: PendulumParams | None = None,
    t_bounds: tuple[float, float] = (0.2, 20.0),
    effort_weight: float = 1e-3,
) -> Problem:
    """Minimum-time swing-up: objective T + ε ∫u² dt, the duration free within ``t_bounds``."""
    par = params or PendulumParams()
    prob = Problem("pendulum_min_time")
    th, om, u = _pendulum(prob, par, 0.0)
    ph = prob.phase("swing", N=N, duration=t_bounds, duration_guess=5.0)
    ph.ode(th, om)
    ph.dae(_inertia_residual(prob, th, om, u, par))
    ph.running_cost(effort_weight * u**2)
    prob.terminal_cost(ph.T)
    prob.final_state(th, np.pi)
    prob.final_state(om, 0.0)
    return prob


@dataclass(frozen=True)
class WallParams:
    """Soft walls at horizontal distance ±d of the pivot acting on the pendulum tip.

    Attributes:
        d: wall distance [m].
        k: wall stiffness [N/m] (force λ = k · penetration).
    """

    d: float = 0.1
    k: float = 1e5


def soft_walls(
    N: int = 150,
    dt: float = 0.05,
    params: PendulumParams | None = None,
    walls: WallParams | None = None,
    theta0: float = np.pi - 0.2,
) -> Problem:
    """Pendulum leaning on a soft wall near upright, brought to rest upright with least effort.

    The walls are vertical planes at x = ±d; the tip at x = l·sin θ. Each wall force
    ``λ ≥ 0`` is complementary to ``gap + λ/k ≥ 0`` (a one-sided spring), with
    gap_right = d − l sin θ and gap_left = d + l sin θ. Defaults after REFERENCE.md:
    m = 0.1 kg, l = 0.5 m, d = 0.1 m, k = 1e5 N/m, θ0 = π − 0.2.
    """
    par = params or PendulumParams(m=0.1, l=0.5)
    w = walls or WallParams()
    prob = Problem("pendulum_soft_walls")
    th, om, u = _pendulum(prob, par, theta0)
    lam = prob.algebraic("lam", 2, lb=0.0, ub=np.inf)  # right, left wall forces [N]
    s = prob.algebraic("s", 2, lb=0.0, ub=np.inf)  # gap + λ/k [m]
    tip_x = par.l * ca.sin(th)
    gap = ca.vertcat(w.d - tip_x, w.d + tip_x)
    tau_wall = par.l * ca.cos(th) * (lam[1] - lam[0])
    ph = prob.phase("balance", N=N, duration=N * dt)
    ph.ode(th, om)
    ph.dae(_inertia_residual(prob, th, om, u, par, tau_wall))
    ph.equation(s - gap - lam / w.k)
    ph.complementarity(("lam", "lower"), ("s", "lower"))
    ph.running_cost(u**2)
    prob.final_state(th, np.pi)
    prob.final_state(om, 0.0)
    return prob
