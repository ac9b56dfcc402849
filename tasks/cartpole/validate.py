"""The cart-pole plan tracked in MuJoCo (planned force + TVLQR feedback) -> report dict."""

from __future__ import annotations

import numpy as np

from tasks.cartpole.model import CartPoleModel
from tasks.cartpole.problem import build
from tasks.cartpole.scenarios import Scenario
from toolkit.control.feedback import LinearFeedback
from toolkit.plan import Plan
from toolkit.sim.tracking import contact_agreement, track
from toolkit.solve import Solver

#: TVLQR weights on (x [m], θ [rad], ẋ [m/s], θ̇ [rad/s]) and u [N].
Q, R = (1000.0, 1000.0, 10.0, 10.0), (0.1,)
WALLS = ("wall_right", "wall_left")


def validate(plan: Plan, scenario: Scenario, model: CartPoleModel) -> dict:
    """Track the plan in MuJoCo and report how far physics ends from it.

    Returns:
        ``final_state_error`` (max |x_mj(T) − x_plan(T)| over x [m], θ [rad], ẋ [m/s] and
        θ̇ [rad/s]), ``max_position_error`` (cart [m] and angle [rad]), ``max_rate_error``,
        ``max_force`` [N], the final MuJoCo state and, with walls, the contact comparison of
        :func:`toolkit.sim.tracking.contact_agreement` (planned λ against MuJoCo's forces).
    """
    fb = LinearFeedback(Solver(build(scenario, model).problem), plan, Q, R)
    walls = WALLS if scenario.walls else ()
    tr = track(model.mj, fb, plan.duration, watch=walls)
    report = {
        "validated_in": "mujoco",
        "plan_status": plan.status,
        "controller": "planned force + TVLQR",
        "final_state": tr.x[-1].tolist(),
        "final_state_error": float(np.max(np.abs(tr.x[-1] - fb.x_nom[-1]))),
        "max_position_error": tr.error([0, 1]),
        "max_rate_error": tr.error([2, 3]),
        "max_force": float(np.max(np.abs(tr.u))),
    }
    if walls:
        report.update(contact_agreement(tr, plan, plan.y("lam"), walls))
    return report
