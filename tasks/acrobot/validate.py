"""The acrobot plan tracked in MuJoCo (planned elbow torque + TVLQR feedback) -> report dict."""

from __future__ import annotations

import numpy as np

from tasks.acrobot.model import AcrobotModel
from tasks.acrobot.problem import build
from tasks.acrobot.scenarios import Scenario
from toolkit.control.tracking import track_plan
from toolkit.plan import Plan
from toolkit.sim.tracking import report as tracking_report

#: TVLQR weights on (q1, q2 [rad], v1, v2 [rad/s]) and u [N·m].
Q, R = (100.0, 100.0, 10.0, 10.0), (1.0,)


def validate(plan: Plan, scenario: Scenario, model: AcrobotModel) -> dict:
    """Track the plan in MuJoCo and report how far physics ends from it.

    Returns:
        ``final_state_error`` (max |x_mj(T) − x_plan(T)| over angles [rad] and rates [rad/s]),
        ``max_angle_error`` [rad], ``max_rate_error`` [rad/s], ``max_torque`` [N·m] and the
        final MuJoCo state.
    """
    tr, fb = track_plan(model.mj, build(scenario, model).problem, plan, Q, R)
    report = tracking_report(tr, fb, plan, "planned torque + TVLQR")
    report.update(
        max_angle_error=tr.error([0, 1]),
        max_rate_error=tr.error([2, 3]),
        max_torque=float(np.max(np.abs(tr.u))),
    )
    return report
