"""Acrobot swing-up (torque at the elbow only)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from toolkit.problem import Problem

G = 9.81


@dataclass(frozen=True)
class AcrobotParams:
    """Two equal links; angles from hanging down, q2 relative to link 1.

    Attributes:
        m: link mass [kg].
        l: link length [m].
        lc: distance from joint to link centre of mass [m].
        I: link inertia about its centre of mass [kg·m²].
        u_max: elbow torque bound [N·m].
    """

    m: float = 0.5
    l: float = 0.5
    lc: float = 0.2
    I: float = 0.5  # noqa: E741
    u_max: float = 10.0


def dynamics(q, v, u, par: AcrobotParams):
    """Mass matrix M(q) and right-hand side so that M v̇ = rhs (Spong's acrobot)."""
    m, l, lc, I = par.m, par.l, par.lc, par.I  # noqa: E741
    c2, s2 = ca.cos(q[1]), ca.sin(q[1])
    m11 = 2 * I + m * (lc**2 + l**2 + lc**2 + 2 * l * lc * c2)
    m12 = I + m * (lc**2 + l * lc * c2)
    m22 = I + m * lc**2
    M = ca.vertcat(ca.horzcat(m11, m12), ca.horzcat(m12, m22))
    h = m * l * lc * s2
    cor = ca.vertcat(-2 * h * v[0] * v[1] - h * v[1] ** 2, h * v[0] ** 2)
    grav = ca.vertcat(
        m * G * lc * ca.sin(q[0]) + m * G * (l * ca.sin(q[0]) + lc * ca.sin(q[0] + q[1])),
        m * G * lc * ca.sin(q[0] + q[1]),
    )
    return M, ca.vertcat(0, u) - cor - grav


def swing_up(N: int = 100, dt: float = 0.05, params: AcrobotParams | None = None) -> Problem:
    """Swing up from hanging (0, 0) to upright (π, 0) at rest, minimising ∫u² dt."""
    par = params or AcrobotParams()
    prob = Problem("acrobot_swing_up")
    q = prob.state("q", 2, initial=[0.0, 0.0])
    v = prob.state("v", 2, initial=[0.0, 0.0])
    u = prob.control("u", 1, lb=-par.u_max, ub=par.u_max)
    M, rhs = dynamics(q, v, u, par)
    ph = prob.phase("swing", N=N, duration=N * dt)
    ph.ode(q, v)
    ph.dae(M @ prob.der(v) - rhs)
    ph.running_cost(u**2)
    prob.final_state(q, [np.pi, 0.0])
    prob.final_state(v, [0.0, 0.0])
    return prob
