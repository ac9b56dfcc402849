"""The pendulum plan tracked in MuJoCo (planned torques + TVLQR feedback) -> report dict."""

from __future__ import annotations

import numpy as np

from tasks.pendulum.model import PendulumModel
from tasks.pendulum.problem import build
from tasks.pendulum.scenarios import Scenario
from toolkit.control.tracking import track_plan
from toolkit.plan import Plan
from toolkit.sim.tracking import contact_agreement
from toolkit.sim.tracking import report as tracking_report

#: TVLQR weights on (θ [rad], ω [rad/s]) and u [N·m].
Q, R = (100.0, 10.0), (1.0,)


def validate(plan: Plan, scenario: Scenario, model: PendulumModel) -> dict:
    """Track the plan in MuJoCo and report how far physics ends from it.

    Returns:
        ``final_state_error`` (max |x_mj(T) − x_plan(T)| over θ [rad] and ω [rad/s]),
        ``max_angle_error`` [rad], ``max_rate_error`` [rad/s], ``max_torque`` [N·m], the final
        MuJoCo state and, with walls, the contact comparison of :func:`contact_agreement`.
    """
    walls = ("wall_right", "wall_left") if scenario.walls else ()
    tr, fb = track_plan(model.mj, build(scenario, model).problem, plan, Q, R, watch=walls)
    report = tracking_report(tr, fb, plan, "planned torque + TVLQR")
    report.update(
        max_angle_error=tr.error([0]),
        max_rate_error=tr.error([1]),
        max_torque=float(np.max(np.abs(tr.u))),
    )
    if walls:
        report.update(contact_agreement(tr, plan, plan.y("lam"), walls))
    return report
