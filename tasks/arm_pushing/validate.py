"""Validation of an arm push: the plan's audit, then MuJoCo open loop and in closed loop."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tasks.arm_pushing.clearance import audit as clearance_audit
from tasks.arm_pushing.control import ArmMPC, OpenLoop, closed_loop_defaults
from tasks.arm_pushing.model import ArmPushingModel
from tasks.arm_pushing.path import joint_path
from tasks.arm_pushing.problem import push_task
from tasks.arm_pushing.scenarios import Scenario
from tasks.arm_pushing.sim import ArmRollout, ArmSim, mismatched
from tasks.arm_pushing.solve import slider_clearance
from tasks.pushing import (
    ClosedLoopOptions,
    Mismatch,
    PushReference,
    pusher_reference,
    replay_report,
)
from toolkit.plan import Plan

RESIDUAL_TOL = 1e-6
"""Largest dynamics defect, bound violation and complementarity residual of a passed audit."""
SETTLE_S = 0.3
"""Time simulated after the plan's end, the arm holding its last reference [s]."""


def audit(plan: Plan, sc: Scenario, model: ArmPushingModel) -> dict:
    """Residuals and the Coal clearance audit between nodes; ``passed``, ``status``, ``reason``.

    A plan whose arm or tool comes closer than 0 to an obstacle, the table or the slider
    between nodes (Coal, 10x finer than the grid) is "unsafe_between_nodes", not solved.
    """
    out = {"passed": True, "status": "solved", "reason": None}
    for key in ("max_dynamics_defect", "max_complementarity_residual", "max_bound_violation"):
        val = plan.stats.get(key)
        if val is not None and not float(val) <= RESIDUAL_TOL:
            out.update(passed=False, status="residual_above_tolerance",
                       reason=f"{key} {float(val):.1e} above {RESIDUAL_TOL:g}")  # fmt: skip
    path = joint_path(plan, sc, model)
    clr = clearance_audit(model, path.t, path.q, path.x)
    out["clearance"] = clr
    slider = slider_clearance(plan, sc, model)
    out["slider_clearance_m"] = slider
    worst = min(clr["min_clearance_m"], np.inf if slider is None else slider)
    if worst < 0:
        who = clr["worst_pair"] if worst == clr["min_clearance_m"] else "the slider"
        out.update(passed=False, status="unsafe_between_nodes",
                   reason=f"{who} at {worst * 1e3:.1f} mm of an object (Coal audit)")  # fmt: skip
    out["min_clearance_m"] = float(worst)
    return out


def arm_report(rollout: ArmRollout, model: ArmPushingModel) -> dict:
    """The arm's fields of a run: collisions, clearance, limits, torques."""
    q = rollout.q
    over = np.maximum(model.q_lo - q, q - model.q_hi).max()
    return {
        "arm_collisions": int(rollout.arm_collisions),
        "arm_collision_pairs": dict(rollout.collision_pairs),
        "min_link_clearance_m": float(np.min(rollout.link_clearance)),
        "max_joint_limit_violation_rad": float(max(0.0, over)),
        "max_torque_ratio": float(rollout.max_torque_ratio),
        "max_tracking_error_rad": float(np.abs(rollout.q - rollout.q_ref).max()),
    }


@dataclass
class Validation:
    """The report and what produced it (rollouts and controller)."""

    report: dict
    reference: PushReference | None = None
    open_loop: ArmRollout | None = None
    closed_loop: ArmRollout | None = None
    controller: ArmMPC | None = None


def run_open_loop(plan: Plan, sc: Scenario, model: ArmPushingModel):
    """The joint plan executed open loop: computed torque on the planned q, v, a, f."""
    ref = pusher_reference(plan, push_task(sc), model.params)
    sim = ArmSim(model)
    sim.reset(sc.start, joint_path(plan, sc, model).q[0])
    roll = sim.rollout(OpenLoop(plan, sc, model), ref.duration + SETTLE_S)
    rep = replay_report(ref, roll)
    rep.update(arm_report(roll, model))
    return roll, rep


def run_closed_loop(plan: Plan, sc: Scenario, model: ArmPushingModel,
                    options: ClosedLoopOptions | None = None,
                    world: Mismatch | None = None,
                    progress: Callable[[float, float, dict], None] | None = None):  # fmt: skip
    """The push re-planned from MuJoCo's state (see :class:`ArmMPC`; 10 Hz by default).

    The sensing of ``options`` applies as in the point pusher's closed loop: the controller
    sees the slider through the camera model (noise, latency) and a filter; MuJoCo's slider
    has ``world``'s friction and mass scales (:func:`tasks.arm_pushing.sim.mismatched`). The
    report adds the settings fields (:meth:`ClosedLoopOptions.report`: control_rate_hz,
    horizon_intervals, fewest_intervals, pose_noise, latency_s, seed, late_policy,
    time_budget_s, warm_start), the world's friction_scale and mass_scale,
    ``replan_ipopt_options`` and the estimate's errors.

    Args:
        plan: The joint plan.
        sc: Its scenario.
        model: Its model.
        options: Closed-loop settings (None: :func:`closed_loop_defaults`, the arm's).
        world: How MuJoCo's slider differs from the planner's (None: not at all).
        progress: called at every control tick with (simulated time [s], the rollout's
            length [s], the re-plan summary), e.g. ``tasks.pushing.ClosedLoopBar``.
    """
    opt = closed_loop_defaults() if options is None else options
    world = Mismatch() if world is None else world
    ref = pusher_reference(plan, push_task(sc), model.params)
    ex = opt.execution
    length = ref.duration + ex.settle_s
    tick = None if progress is None else (lambda t, summary: progress(t, length, summary))
    ctrl = ArmMPC(sc, model, plan, opt, on_tick=tick)
    sim = ArmSim(mismatched(model, world))
    sim.reset(sc.start, joint_path(plan, sc, model).q[0])
    roll = sim.rollout(ctrl, length, control_period=ex.control_period)
    rep = replay_report(ref, roll)
    rep.update(arm_report(roll, model))
    rep.update(ctrl.summary())
    rep.update(opt.report())
    rep.update(world.report())
    rep["replan_ipopt_options"] = ctrl.mpc.ipopt_options()
    rep.update(ctrl.mpc.estimator.report())
    return roll, rep, ctrl


def run_validation(plan: Plan, sc: Scenario, model: ArmPushingModel, open_loop: bool = True,
                   closed_loop: bool = True, options: ClosedLoopOptions | None = None,
                   log: Callable[[str], None] | None = None,
                   world: Mismatch | None = None,
                   progress: Callable[[float, float, dict], None] | None = None,
                   ) -> Validation:  # fmt: skip
    """Audit the plan, then run it open loop and in closed loop (a failed audit runs nothing).

    ``options``, ``world`` and ``progress`` are those of :func:`run_closed_loop` (the open
    loop runs the planner's world).
    """
    out = Validation({"min_clearance_m": None, "sim": None, "closed_loop": None, "audit": None})
    if not plan.success:
        return out
    out.reference = pusher_reference(plan, push_task(sc), model.params)
    check = audit(plan, sc, model)
    out.report.update(min_clearance_m=check["min_clearance_m"], audit=check)
    if not check["passed"]:
        return out
    if open_loop:
        if log:
            log("open loop: the joint plan under computed torque in MuJoCo ...")
        out.open_loop, out.report["sim"] = run_open_loop(plan, sc, model)
    if closed_loop:
        if log:
            grid = (options or closed_loop_defaults()).grid
            log(f"closed loop: re-planning at {1.0 / grid.replan_period:g} Hz in MuJoCo ...")
        out.closed_loop, out.report["closed_loop"], out.controller = run_closed_loop(
            plan, sc, model, options, world, progress
        )
    return out


def validate(
    plan: Plan,
    scenario: Scenario,
    model: ArmPushingModel,
    *,
    open_loop: bool = True,
    closed_loop: bool = True,
    options: ClosedLoopOptions | None = None,
    world: Mismatch | None = None,
) -> dict:
    """The task contract's validation: the report of :func:`run_validation`.

    Args:
        plan: The joint plan.
        scenario: Its scenario.
        model: Its model.
        open_loop: Run the joint plan open loop under computed torque.
        closed_loop: Run the closed loop.
        options: Closed-loop settings (None: :func:`closed_loop_defaults`, the arm's).
        world: How MuJoCo's slider differs from the planner's in the closed loop.
    """
    return run_validation(plan, scenario, model, open_loop, closed_loop, options,
                          world=world).report  # fmt: skip
