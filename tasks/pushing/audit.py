"""The audit of a pushing plan beyond its solver: clearance between nodes, residuals, bounds."""

from __future__ import annotations

import numpy as np

from tasks.pushing.model import SliderParams
from tasks.pushing.reference import PushReference
from tasks.pushing.scenarios import Scenario
from toolkit.geometry.audit import ClearanceReport, PoseTrack, audit_tracks
from toolkit.geometry.shapes import box, rot_z
from toolkit.plan import Plan

AUDIT_HEIGHT = 0.2
"""Height [m] of the slider box in the clearance audit (obstacles are taller, all at z = 0)."""


RESIDUAL_TOL = 1e-6
"""Largest dynamics defect, bound violation and complementarity residual of a passed audit."""


def clearance_report(
    ref: PushReference, task: Scenario, params: SliderParams
) -> ClearanceReport | None:
    """Slider-obstacle signed distances along the plan (Coal, 10x finer than the grid)."""
    if not task.obstacles:
        return None
    track = PoseTrack(
        "slider",
        box([2 * params.half_x, 2 * params.half_y, AUDIT_HEIGHT]),
        times=ref.t,
        positions=np.column_stack([ref.slider_pose[:, :2], np.zeros(len(ref.t))]),
        rotations=np.stack([rot_z(a) for a in ref.slider_pose[:, 2]]),
    )
    return audit_tracks([track], list(task.obstacles), ref.t)


def clearance(ref: PushReference, task: Scenario, params: SliderParams) -> float | None:
    """Smallest planned slider-obstacle signed distance (Coal, 10x finer than the grid) [m]."""
    rep = clearance_report(ref, task, params)
    return None if rep is None else float(rep.min_distance)


def audit(plan: Plan, ref: PushReference, task: Scenario, params: SliderParams) -> dict:
    """Check a solved plan beyond the solver: clearance between nodes, residuals, bounds.

    Returns:
        ``passed``; ``status`` ("solved", or "unsafe_between_nodes",
        "residual_above_tolerance", "bound_violated"); ``reason`` (words, None if passed);
        ``min_clearance_m`` (None without obstacles), ``worst_obstacle``, ``worst_time_s``.
    """
    out = {"passed": True, "status": "solved", "reason": None, "min_clearance_m": None,
           "worst_obstacle": None, "worst_time_s": None}  # fmt: skip
    st = plan.stats
    checks = (
        ("max_dynamics_defect", "residual_above_tolerance", "dynamics defect"),
        ("max_complementarity_residual", "residual_above_tolerance", "complementarity residual"),
        ("max_bound_violation", "bound_violated", "bound violation"),
    )
    for key, status, words in checks:
        val = st.get(key)
        if val is not None and not float(val) <= RESIDUAL_TOL:
            out.update(passed=False, status=status,
                       reason=f"{words} {float(val):.1e} above {RESIDUAL_TOL:g}")  # fmt: skip
    rep = clearance_report(ref, task, params)
    if rep is not None:
        w = rep.worst
        out.update(min_clearance_m=float(rep.min_distance), worst_obstacle=w.obstacle,
                   worst_time_s=float(w.time))  # fmt: skip
        if rep.min_distance < 0:
            out.update(
                passed=False,
                status="unsafe_between_nodes",
                reason=f"the slider enters {w.obstacle} by {-rep.min_distance * 1e3:.1f} mm "
                f"at t = {w.time:.2f} s, between grid nodes (Coal audit, {rep.factor}x finer "
                f"than the grid); try a larger --N",
            )
    return out
