"""The verdict of a pushing run (exit code and why, in words) and its console summary."""

from __future__ import annotations

import numpy as np

from tasks.pushing.scenarios import Scenario
from toolkit.plan import Plan

POSITION_TOL = 0.02
"""Largest final slider position error [m] of a closed loop on target."""
HEADING_TOL_DEG = 5.0
"""Largest final slider heading error [deg] of a closed loop on target."""
PENETRATION_TOL = 1e-3
"""Deepest slider-obstacle penetration [m] in MuJoCo of a closed loop on target."""

_SOLVER_WORDS = {
    "infeasible": "Ipopt found no feasible point (the goal may not be reachable around the "
    "obstacles within the bounds)",
    "max_iterations": "Ipopt stopped at its iteration limit",
    "complementarity_not_reached": "the contact complementarity was not reached",
    "time_limit": "the solve ran out of time",
}


def verdict(plan: Plan, rep: dict, solver_status: str) -> tuple[int, str]:
    """Exit code and reason of a run.

    0: solved, audit passed and (if run) the closed loop on target; 1: a valid request not
    achieved (not solved, failed audit, closed loop off target); the reason says which.
    The open loop is reported but not judged (pushing is open-loop unstable).
    """
    if solver_status != "solved":
        words = _SOLVER_WORDS.get(solver_status.split(":")[0], solver_status)
        return 1, f"not solved ({solver_status}): {words}"
    audit = rep.get("audit") or {}
    if not audit.get("passed", True):
        return 1, f"{plan.status}: {audit['reason']}"
    cl = rep.get("closed_loop")
    if cl:
        pos, head = cl["final_position_error_m"], np.degrees(cl["final_heading_error_rad"])
        misses = []
        if pos > POSITION_TOL or abs(head) > HEADING_TOL_DEG:
            misses.append(
                f"ends {pos * 100:.1f} cm / {abs(head):.1f} deg from the goal (target "
                f"{POSITION_TOL * 100:g} cm / {HEADING_TOL_DEG:g} deg)"
            )
        if cl["max_penetration_m"] > PENETRATION_TOL:
            misses.append(
                f"penetrates an obstacle by {cl['max_penetration_m'] * 1e3:.1f} mm "
                f"(tolerated {PENETRATION_TOL * 1e3:g} mm)"
            )
        if misses:
            return 1, f"closed loop off target: it {' and '.join(misses)}"
        return 0, "solved, audit passed, closed loop on target"
    return 0, "solved, audit passed (closed loop not run)"


def durations_text(plan: Plan, task: Scenario) -> str:
    """Durations in words: "duration 13.20 s", or per phase and their sum for several."""
    if len(plan.phases) == 1:
        return f"duration {plan.duration:.2f} s"
    parts = " + ".join(f"{ph} {plan.durations[ph]:.2f} s" for ph in plan.phases)
    return f"durations {parts} = {plan.duration:.2f} s"


def clearance_text(rep: dict, task: Scenario) -> str:
    """The audited clearance in words (no obstacles, not audited, or the value)."""
    if not task.obstacles:
        return "no obstacles"
    c = rep.get("min_clearance_m")
    if c is None:
        return "clearance not audited (no solved plan)"
    return f"min clearance {c * 1000:.1f} mm between nodes"


def print_summary(name: str, task: Scenario, plan: Plan, rep: dict, solver_status: str) -> None:
    """Print the solve, open-loop and closed-loop lines of a run."""
    st = plan.stats
    free = task.duration is None and solver_status == "solved"
    status = (
        plan.status if plan.status == solver_status else (f"{plan.status} (Ipopt: {solver_status})")
    )
    print(
        f"{name}: {status} in {st.get('solve_time_s', 0):.2f} s, "
        f"{st.get('iterations')} it, {st.get('homotopy_steps')} homotopy steps"
        + (f"; {durations_text(plan, task)}" if free else "")
    )
    if solver_status == "solved":
        print(
            f"residuals: dynamics {st.get('max_dynamics_defect', np.nan):.1e}, complementarity "
            f"{st.get('max_complementarity_residual', np.nan):.1e}; {clearance_text(rep, task)}"
        )
    sim, cl = rep.get("sim") or {}, rep.get("closed_loop") or {}
    if sim:
        print(
            f"MuJoCo open loop: final error {sim['final_position_error_m'] * 100:.2f} cm / "
            f"{np.degrees(sim['final_heading_error_rad']):.1f} deg, rms "
            f"{sim['rms_position_error_m'] * 100:.2f} cm"
        )
        print(
            f"penetration {sim['max_penetration_m'] * 1000:.1f} mm, contact agreement "
            f"{sim['contact_agreement']:.2f}"
        )
    else:
        print("MuJoCo open loop: not run")
    if cl:
        print(
            f"MuJoCo closed loop: final error {cl['final_position_error_m'] * 100:.2f} cm / "
            f"{np.degrees(cl['final_heading_error_rad']):.1f} deg, penetration "
            f"{cl['max_penetration_m'] * 1000:.1f} mm; {cl['replans']} re-plans at "
            f"{cl['control_rate_hz']:.0f} Hz, median {cl['replan_time_median_s'] * 1e3:.0f} ms, "
            f"max {cl['replan_time_max_s'] * 1e3:.0f} ms, {cl['fallbacks']} fallbacks"
            + (f", {cl['failed_solves']} failed re-plans" if cl.get("failed_solves") else "")
            + (f", {cl['deadline_misses']} deadline misses" if cl.get("deadline_misses") else "")
        )
    else:
        print("MuJoCo closed loop: not run")
