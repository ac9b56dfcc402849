"""Validation of a pushing plan in MuJoCo: clearance audit, open-loop replay, closed loop."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tasks.pushing.closed_loop import ClosedLoopOptions, PushMPC, run_closed_loop
from tasks.pushing.model import SliderParams
from tasks.pushing.reference import PushReference, pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.scenarios import Scenario
from tasks.pushing.sim import Rollout
from toolkit.geometry.audit import PoseTrack, audit_tracks
from toolkit.geometry.shapes import box, rot_z
from toolkit.plan import Plan

AUDIT_HEIGHT = 0.2
"""Height [m] of the slider box in the clearance audit (obstacles are taller, all at z = 0)."""


def clearance(ref: PushReference, task: Scenario, params: SliderParams) -> float | None:
    """Smallest planned slider-obstacle signed distance (Coal, 10x finer than the grid) [m]."""
    if not task.obstacles:
        return None
    track = PoseTrack(
        "slider",
        box([2 * params.half_x, 2 * params.half_y, AUDIT_HEIGHT]),
        times=ref.t,
        positions=np.column_stack([ref.slider_pose[:, :2], np.zeros(len(ref.t))]),
        rotations=np.stack([rot_z(a) for a in ref.slider_pose[:, 2]]),
    )
    return float(audit_tracks([track], list(task.obstacles), ref.t).min_distance)


@dataclass
class Validation:
    """What a validation run produced.

    Attributes:
        report: ``min_clearance_m``, ``sim`` (open-loop replay report or None) and
            ``closed_loop`` (closed-loop report or None); all None for a failed plan.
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
) -> Validation:
    """Audit the plan's clearance, replay it open loop and run it in closed loop in MuJoCo.

    Args:
        plan: A plan of the scenario.
        scenario: The scenario.
        model: Its scene (:func:`tasks.pushing.model.load_model`).
        open_loop: Run the open-loop replay.
        closed_loop: Run the closed loop (re-planning at 10 Hz).
        options: Closed-loop settings (default :class:`ClosedLoopOptions`).
        log: Called with a line of progress before the closed loop starts.

    Returns:
        The report and the rollouts.
    """
    out = Validation({"min_clearance_m": None, "sim": None, "closed_loop": None})
    if not plan.success:
        return out
    out.reference = ref = pusher_reference(plan, scenario, model.params)
    out.report["min_clearance_m"] = clearance(ref, scenario, model.params)
    if open_loop:
        out.open_loop, out.report["sim"] = replay(model, ref)
    if closed_loop:
        if log is not None:
            log("closed loop: re-planning in MuJoCo ...")
        out.closed_loop, out.report["closed_loop"], out.controller = run_closed_loop(
            scenario, model, plan, options
        )
    return out


def validate(plan: Plan, scenario: Scenario, model, **kwargs) -> dict:
    """The task contract's validation: the report of :func:`run_validation` (JSON-ready)."""
    return run_validation(plan, scenario, model, **kwargs).report
