"""The recommended solve of a reach: polytope form warm-started from the signed-distance plan."""

from __future__ import annotations

import dataclasses

from tasks.reach.model import ReachModel
from tasks.reach.problem import build, build_with_guess
from tasks.reach.scenarios import Scenario
from toolkit.plan import Plan

#: δ at which the warm-started polytope homotopy starts.
WARM_DELTA = 1e-2


def plan(scenario: Scenario, model: ReachModel, *, progress=None, warm_start: bool = True) -> Plan:
    """Solve the reach in ``scenario.formulation``.

    The polytope form is started from the signed-distance plan (its joint path, torques and
    the KKT points of that path) at δ = 1e-2 when ``warm_start`` is set: the separating-QP
    multipliers are then consistent from the first step and the homotopy needs ~100 Ipopt
    iterations instead of ~400 from the waypoint guess. If the signed-distance solve fails,
    the polytope form starts from the waypoints.

    Args:
        scenario: the reach.
        model: its model (``load_model(scenario)``).
        progress: callback per homotopy step of the final solve (see SolveOptions).
        warm_start: warm-start the polytope form from the signed-distance plan.

    Returns:
        The plan; ``plan.stats["solve_time_s"]`` is its own solve time [s],
        ``"warm_start_solve_time_s"`` that of the signed-distance solve before it (0 when
        none) and ``"total_solve_time_s"`` their sum.
    """
    warm = 0.0
    if scenario.formulation == "polytope" and warm_start:
        sd_scenario = dataclasses.replace(scenario, formulation="signed_distance")
        sd = build(sd_scenario, model).solve()
        warm = sd.stats["solve_time_s"]
        if sd.success:
            tp = build_with_guess(scenario, model, q_guess=sd.x("q"), tau_guess=sd.u("tau"))
            p = tp.with_progress(progress).solve(delta_start=WARM_DELTA)
        else:
            p = build(scenario, model).with_progress(progress).solve()
    else:
        p = build(scenario, model).with_progress(progress).solve()
    p.stats["warm_start_solve_time_s"] = warm
    p.stats["total_solve_time_s"] = p.stats["solve_time_s"] + warm
    return p
