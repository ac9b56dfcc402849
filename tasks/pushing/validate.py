"""Validation of a pushing plan: its audit (clearance between nodes, residuals), MuJoCo runs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tasks.pushing.closed_loop import ClosedLoopOptions, PushMPC, run_closed_loop
from tasks.pushing.model import SliderParams
from tasks.pushing.reference import PushReference, pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.scenarios import Scenario
from tasks.pushing.sim import Rollout, mismatched_scene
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


@dataclass
class Validation:
    """What a validation run produced.

    Attributes:
        report: ``min_clearance_m``, ``sim`` (open-loop replay report or None),
            ``closed_loop`` (closed-loop report or None) and ``audit`` (:func:`audit`); all
            None for a failed solve.
        reference: The plan's pusher reference (None for a failed plan).
        open_loop: The open-loop rollout, if run.
        closed_loop: The closed-loop rollout, if run.
        controller: The closed-loop controller (its re-plan records), if run.
    """

    report: dict
    reference: PushReference | None = None
    open_loop: Rollout | None = None
    closed_loop: Rollout | None = None
    controller: PushMPC | None = None


def run_validation(
    plan: Plan,
    scenario: Scenario,
    model,
    open_loop: bool = True,
    closed_loop: bool = True,
    options: ClosedLoopOptions | None = None,
    log: Callable[[str], None] | None = None,
    progress: Callable[[float, float, dict], None] | None = None,
) -> Validation:
    """Audit the plan, replay it open loop and run it in closed loop in MuJoCo.

    A plan that fails its :func:`audit` is not run in MuJoCo. Both runs happen in the same
    physics: with ``options.friction_scale`` or ``mass_scale`` other than 1 the open-loop
    replay, like the closed loop, runs MuJoCo's slider with the scaled friction and mass
    (its report then says so in ``friction_scale`` and ``mass_scale``).

    Args:
        plan: A plan of the scenario.
        scenario: The scenario.
        model: Its scene (:func:`tasks.pushing.model.load_model`).
        open_loop: Run the open-loop replay.
        closed_loop: Run the closed loop (re-planning at 10 Hz).
        options: Closed-loop settings (default :class:`ClosedLoopOptions`); its friction and
            mass scales apply to both runs.
        log: Called with a line of progress before each MuJoCo run.
        progress: Called during the closed loop with (simulated time [s], its end [s],
            re-plan summary) at every control tick.

    Returns:
        The report and the rollouts.
    """
    out = Validation({"min_clearance_m": None, "sim": None, "closed_loop": None, "audit": None})
    if not plan.success:
        return out
    out.reference = ref = pusher_reference(plan, scenario, model.params)
    check = audit(plan, ref, scenario, model.params)
    out.report["min_clearance_m"] = check["min_clearance_m"]
    out.report["audit"] = check
    if not check["passed"]:
        return out
    if open_loop:
        if log is not None:
            log("open loop: replaying the plan in MuJoCo ...")
        opt = options or ClosedLoopOptions()
        scene = mismatched_scene(model, opt.friction_scale, opt.mass_scale)
        out.open_loop, out.report["sim"] = replay(scene, ref)
        out.report["sim"].update(friction_scale=float(opt.friction_scale),
                                 mass_scale=float(opt.mass_scale))  # fmt: skip
    if closed_loop:
        if log is not None:
            log("closed loop: re-planning in MuJoCo ...")
        out.closed_loop, out.report["closed_loop"], out.controller = run_closed_loop(
            scenario, model, plan, options, progress=progress
        )
    return out


def validate(plan: Plan, scenario: Scenario, model, **kwargs) -> dict:
    """The task contract's validation: the report of :func:`run_validation` (JSON-ready)."""
    return run_validation(plan, scenario, model, **kwargs).report
