"""The pendulum problem: swing-up (fixed or minimum time) and balancing against soft walls."""

from __future__ import annotations

import casadi as ca
import numpy as np

from tasks.pendulum.model import PendulumModel
from tasks.pendulum.scenarios import Scenario
from toolkit.errors import ProblemError
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.task import TaskProblem


def build(scenario: Scenario, model: PendulumModel) -> TaskProblem:
    """State the problem: θ̈ from the pendulum's equation, end upright at rest.

    The dynamics row is ``m l² ω̇ + b ω + m g l sin θ − u − τ_wall = 0``. With walls,
    vertical planes at x = ±d meet the tip at x = l sin θ: each wall force ``λ ≥ 0`` is
    complementary to ``s = gap + λ/k ≥ 0`` (a one-sided spring), gaps ``d ∓ l sin θ``.
    """
    sc, md = scenario, model
    if sc.walls and md.wall_d is None:
        raise ProblemError(f"scenario {sc.name} needs walls; {sc.model} has none")
    prob = Problem(sc.name)
    th = prob.state("theta", 1, initial=sc.theta0)
    om = prob.state("omega", 1, initial=0.0)
    u = prob.control("u", 1, lb=-md.u_max, ub=md.u_max)
    tau_wall = 0.0
    if sc.walls:
        lam = prob.algebraic("lam", 2, lb=0.0, ub=np.inf)  # right, left wall forces [N]
        s = prob.algebraic("s", 2, lb=0.0, ub=np.inf)  # gap + λ/k [m]
        tip_x = md.l * ca.sin(th)
        gap = ca.vertcat(md.wall_d - tip_x, md.wall_d + tip_x)
        tau_wall = md.l * ca.cos(th) * (lam[1] - lam[0])
    if sc.min_time:
        ph = prob.phase("swing", N=sc.N, duration=sc.t_bounds, duration_guess=sc.t_guess)
    else:
        ph = prob.phase("balance" if sc.walls else "swing", N=sc.N, duration=sc.N * sc.dt)
    ph.ode(th, om)
    ph.dae(
        md.m * md.l**2 * prob.der(om)
        + md.damping * om
        + md.m * md.g * md.l * ca.sin(th)
        - u
        - tau_wall
    )
    if sc.walls:
        ph.equation(s - gap - lam / md.wall_k)
        ph.complementarity(("lam", "lower"), ("s", "lower"))
    ph.running_cost(sc.effort_weight * u**2)
    if sc.min_time:
        prob.terminal_cost(ph.T)
    prob.final_state(th, np.pi)
    prob.final_state(om, 0.0)
    return TaskProblem(prob)


def plan(scenario: Scenario, model: PendulumModel) -> Plan:
    """Solve the problem from the declared guess with the default options."""
    return build(scenario, model).solve()
