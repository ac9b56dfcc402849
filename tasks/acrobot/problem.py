"""The acrobot swing-up problem (Spong's equations, torque at the elbow only)."""

from __future__ import annotations

import casadi as ca

from tasks.acrobot.model import AcrobotModel
from tasks.acrobot.scenarios import Scenario
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.task import TaskProblem


def dynamics(q, v, u, md: AcrobotModel):
    """Mass matrix M(q) and right-hand side with M v̇ = rhs (casadi; q2 relative to link 1).

    Args:
        q: angles (2,) [rad], 0 hanging down.
        v: angular velocities (2,) [rad/s].
        u: elbow torque [N·m].
        md: the link numbers.
    """
    m, l, lc, I, g = md.m, md.l, md.lc, md.I, md.g  # noqa: E741
    c2, s2 = ca.cos(q[1]), ca.sin(q[1])
    m11 = 2 * I + m * (lc**2 + l**2 + lc**2 + 2 * l * lc * c2)
    m12 = I + m * (lc**2 + l * lc * c2)
    m22 = I + m * lc**2
    M = ca.vertcat(ca.horzcat(m11, m12), ca.horzcat(m12, m22))
    h = m * l * lc * s2
    cor = ca.vertcat(-2 * h * v[0] * v[1] - h * v[1] ** 2, h * v[0] ** 2)
    grav = ca.vertcat(
        m * g * lc * ca.sin(q[0]) + m * g * (l * ca.sin(q[0]) + lc * ca.sin(q[0] + q[1])),
        m * g * lc * ca.sin(q[0] + q[1]),
    )
    return M, ca.vertcat(0, u) - cor - grav


def build(scenario: Scenario, model: AcrobotModel) -> TaskProblem:
    """Swing up from rest at ``q0`` to ``q_goal`` at rest, minimising ∫u² dt."""
    sc = scenario
    prob = Problem(sc.name)
    q = prob.state("q", 2, initial=list(sc.q0))
    v = prob.state("v", 2, initial=[0.0, 0.0])
    u = prob.control("u", 1, lb=-model.u_max, ub=model.u_max)
    M, rhs = dynamics(q, v, u, model)
    ph = prob.phase("swing", N=sc.N, duration=sc.N * sc.dt)
    ph.ode(q, v)
    ph.dae(M @ prob.der(v) - rhs)
    ph.running_cost(u**2)
    prob.final_state(q, list(sc.q_goal))
    prob.final_state(v, [0.0, 0.0])
    return TaskProblem(prob)


def plan(scenario: Scenario, model: AcrobotModel) -> Plan:
    """Solve the problem from the declared guess with the default options."""
    return build(scenario, model).solve()
