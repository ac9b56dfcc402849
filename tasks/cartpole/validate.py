"""The cart-pole plan tracked in MuJoCo (planned force + TVLQR feedback) -> report dict."""

from __future__ import annotations

import numpy as np

from tasks.cartpole.model import CartPoleModel
from tasks.cartpole.problem import build
from tasks.cartpole.scenarios import Scenario
from toolkit.control.tracking import track_plan
from toolkit.plan import Plan
from toolkit.sim.tracking import contact_agreement
from toolkit.sim.tracking import report as tracking_report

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
    walls = WALLS if scenario.walls else ()
    tr, fb = track_plan(model.mj, build(scenario, model).problem, plan, Q, R, watch=walls)
    report = tracking_report(tr, fb, plan, "planned force + TVLQR")
    report.update(
        max_position_error=tr.error([0, 1]),
        max_rate_error=tr.error([2, 3]),
        max_force=float(np.max(np.abs(tr.u))),
    )
    if walls:
        report.update(contact_agreement(tr, plan, plan.y("lam"), walls))
    return report
