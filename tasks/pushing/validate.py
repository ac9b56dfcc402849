"""Validation of a pushing plan: its audit (clearance between nodes, residuals), MuJoCo runs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from tasks.pushing.audit import audit, clearance, clearance_report  # noqa: F401 (public here)
from tasks.pushing.closed_loop import ClosedLoopOptions, PushMPC, run_closed_loop
from tasks.pushing.closed_loop_options import closed_loop_defaults
from tasks.pushing.reference import PushReference, pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.scenarios import Scenario
from tasks.pushing.sim import Mismatch, Rollout, mismatched_scene
from toolkit.plan import Plan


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
    world: Mismatch | None = None,
) -> Validation:
    """Audit the plan, replay it open loop and run it in closed loop in MuJoCo.

    A plan that fails its :func:`audit` (here, or in :func:`tasks.pushing.plan`, which then
    marked it not solved) is not run in MuJoCo; its report holds the audit. Both runs happen
    in the same physics, ``world``: with scales other than 1 the open-loop replay, like the
    closed loop, runs MuJoCo's slider with the scaled friction and mass (its report says so in
    ``friction_scale`` and ``mass_scale``).

    Args:
        plan: A plan of the scenario.
        scenario: The scenario.
        model: Its scene (:func:`tasks.pushing.model.load_model`).
        open_loop: Run the open-loop replay.
        closed_loop: Run the closed loop (re-planning at 10 Hz).
        options: Closed-loop settings (None: :func:`closed_loop_defaults`).
        log: Called with a line of progress before each MuJoCo run.
        progress: Called during the closed loop with (simulated time [s], its end [s],
            re-plan summary) at every control tick.
        world: How MuJoCo's slider differs from the planner's, in both runs (None:
            ``Mismatch()``, not at all).

    Returns:
        The report and the rollouts.
    """
    world = Mismatch() if world is None else world
    out = Validation({"min_clearance_m": None, "sim": None, "closed_loop": None, "audit": None})
    failed = plan.stats.get("task_audit")  # a plan tasks.pushing.plan audited and refused
    if not plan.success and failed is None:
        return out
    out.reference = ref = pusher_reference(plan, scenario, model.params)
    check = failed if not plan.success else audit(plan, ref, scenario, model.params)
    out.report["min_clearance_m"] = check["min_clearance_m"]
    out.report["audit"] = check
    if not check["passed"]:
        return out
    if open_loop:
        if log is not None:
            log("open loop: replaying the plan in MuJoCo ...")
        out.open_loop, out.report["sim"] = replay(mismatched_scene(model, world), ref)
        out.report["sim"].update(world.report())
    if closed_loop:
        if log is not None:
            log("closed loop: re-planning in MuJoCo ...")
        out.closed_loop, out.report["closed_loop"], out.controller = run_closed_loop(
            scenario, model, plan, options, progress=progress, world=world
        )
    return out


def validate(
    plan: Plan,
    scenario: Scenario,
    model,
    *,
    open_loop: bool = True,
    closed_loop: bool = True,
    options: ClosedLoopOptions | None = None,
    world: Mismatch | None = None,
) -> dict:
    """The task contract's validation: the report of :func:`run_validation` (JSON-ready).

    Args:
        plan: A plan of the scenario.
        scenario: The scenario.
        model: Its scene.
        open_loop: Run the open-loop replay.
        closed_loop: Run the closed loop.
        options: Closed-loop settings (None: :func:`closed_loop_defaults`).
        world: How MuJoCo's slider differs from the planner's (None: not at all).
    """
    return run_validation(plan, scenario, model, open_loop, closed_loop,
                          options or closed_loop_defaults(), world=world).report  # fmt: skip
