"""The cart-pole problem: swing-up (fixed or minimum time), optionally between soft walls."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from tasks.cartpole.dynamics import CartPoleParams, SoftWalls, mass_matrix_rhs, wall_terms
from tasks.cartpole.model import CartPoleModel
from tasks.cartpole.scenarios import Scenario
from toolkit.errors import ProblemError
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.task import TaskProblem


def build(scenario: Scenario, model: CartPoleModel) -> TaskProblem:
    """State the problem of a scenario with the model's numbers (see :func:`swing_up_problem`).

    Raises:
        ProblemError: a scenario with walls on a model without them.
    """
    sc = scenario
    if sc.walls and model.walls is None:
        raise ProblemError(f"scenario {sc.name} needs walls; {sc.model} has none")
    par = replace(model.params, x_max=float(sc.x_max))
    prob = swing_up_problem(
        sc.name,
        par,
        sc.N,
        sc.t_bounds if sc.min_time else sc.N * sc.dt,
        walls=model.walls if sc.walls else None,
        effort_weight=sc.effort_weight,
        duration_guess=sc.t_guess if sc.min_time else None,
    )
    return TaskProblem(prob)


def plan(scenario: Scenario, model: CartPoleModel) -> Plan:
    """Solve the problem from the declared guess with the default options."""
    return build(scenario, model).solve()


def swing_up_problem(
    name: str,
    par: CartPoleParams,
    N: int,
    duration: float | tuple[float, float],
    walls: SoftWalls | None = None,
    effort_weight: float = 1.0,
    duration_guess: float | None = None,
    scheme: str = "implicit_euler",
    horizon_constant: bool = False,
) -> Problem:
    """Swing up from (0, 0) to (0, π) at rest, minimising effort_weight ∫u² dt (+ T if free).

    With walls, each wall force ``λ ≥ 0`` on the tip is complementary to ``s = gap + λ/k ≥ 0``
    (a one-sided spring: λ = k · penetration past the wall, 0 otherwise).

    Args:
        name: problem name.
        par: the cart-pole numbers.
        N: number of intervals.
        duration: fixed duration [s], or bounds (lo, hi) of a free one (minimum time).
        walls: soft walls on the tip, or None.
        effort_weight: weight of ∫u² dt.
        duration_guess: guess of a free duration [s].
        scheme: "implicit_euler" or a collocation scheme of :mod:`toolkit.problem`.
        horizon_constant: the fixed duration is the constant "H", which a receding-horizon
            controller can shrink between solves without rebuilding.
    """
    prob = Problem(name)
    q = prob.state("q", 2, lb=[-par.x_max, -np.inf], ub=[par.x_max, np.inf], initial=[0.0, 0.0])
    v = prob.state("v", 2, initial=[0.0, 0.0])
    u = prob.control("u", 1, lb=-par.u_max, ub=par.u_max)
    if walls is not None:
        lam = prob.algebraic("lam", 2, lb=0.0, ub=np.inf)  # right, left wall force [N]
        s = prob.algebraic("s", 2, lb=0.0, ub=np.inf)  # gap + λ/k [m]
    M, rhs = mass_matrix_rhs(q, v, u, par)
    free = isinstance(duration, tuple)
    if free:
        ph = prob.phase("swing", N=N, duration=duration, duration_guess=duration_guess)
    else:
        T = prob.constant("H", 1, value=duration) if horizon_constant else duration
        ph = prob.phase("swing", N=N, duration=T, scheme=scheme)
    ph.ode(q, v)
    if walls is None:
        ph.dae(M @ prob.der(v) - rhs)
    else:
        gap, Q = wall_terms(q, lam, par, walls)
        ph.dae(M @ prob.der(v) - rhs - Q)
        ph.equation(s - gap - lam / walls.k)
        ph.complementarity(("lam", "lower"), ("s", "lower"))
    ph.running_cost(effort_weight * u**2)
    if free:
        prob.terminal_cost(ph.T)
    prob.final_state(q, [0.0, np.pi])
    prob.final_state(v, [0.0, 0.0])
    return prob
