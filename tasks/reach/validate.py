"""Checks of a reach plan: torque replay in MuJoCo and the Coal clearance audit."""

from __future__ import annotations

import numpy as np

from tasks.reach.model import ReachModel, ee_positions
from tasks.reach.scenarios import Scenario
from toolkit.geometry.audit import ClearanceReport, audit_plan
from toolkit.plan import Plan
from toolkit.sim.torque_replay import TorqueRollout, replay_torques

KP, KD = 900.0, 60.0  # replay PD gains [1/s²], [1/s], scaled by M(q): ω = 30 rad/s, ζ = 1
AUDIT_FACTOR = 10  # audit samples per plan interval


def replay(
    plan: Plan,
    scenario: Scenario,
    model: ReachModel,
    kp: float = KP,
    kd: float = KD,
    settle: float = 0.0,
) -> tuple[TorqueRollout, dict]:
    """Replay a reach plan in MuJoCo (planned torques + PD on the plan) and measure it.

    Torques, not position targets, because the torques are what the planner optimised: a
    position servo would ignore them and test only the kinematics. Pure open loop is not
    usable: the arm has no gravity or stiffness to hold it, so the O(h) error of implicit Euler
    (h = 50 ms) integrates into a drift (~14 cm at the end effector, measured). The PD term
    (scaled by MuJoCo's mass matrix, :func:`toolkit.sim.torque_replay.replay_torques`) is
    reported: on two_boxes it peaks at 0.65 N m (limit 10 N m) and its RMS is about half the
    feed-forward's on joints 1–2 (0.15 vs 0.30 N m), a tenth on joint 3.

    Args:
        plan: a reach plan.
        scenario: its scenario (goal, obstacles).
        model: its model.
        kp: PD stiffness [1/s²].
        kd: PD damping [1/s].
        settle: hold time after the plan [s].

    Returns:
        (rollout, metrics): the rollout and a dict with ``final_position_error_m`` (end
        effector vs the goal B at the plan's end), ``rms_position_error_m`` (end effector vs
        the planned end effector over time), ``max_penetration_m`` (MuJoCo geom distances links
        vs obstacles), ``min_distance_m``, ``contact_steps`` (steps with a link–obstacle
        contact), ``clipped_steps``, ``max_feedback_torque_nm``, ``kp``, ``kd`` (and
        ``settled_position_error_m`` after a settle).
    """
    m = model.mj_model
    watch = [(lk.name, ob.name) for lk in model.links for ob in scenario.obstacles]
    ro = replay_torques(m, plan.t(), plan.x("q"), plan.x("v"), plan.u("tau"), kp=kp, kd=kd,
                        settle=settle, watch=watch)  # fmt: skip
    ee_sim, ee_ref = ee_positions(m, ro.qpos), ee_positions(m, ro.q_ref)
    k_end = int(round(plan.t()[-1] / m.opt.timestep))
    goal = np.asarray(scenario.goal, dtype=float)
    sl = slice(0, k_end + 1)
    metrics = {
        "final_position_error_m": float(np.linalg.norm(ee_sim[k_end, :2] - goal)),
        "rms_position_error_m": float(
            np.sqrt(np.mean(np.sum((ee_sim[sl, :2] - ee_ref[sl, :2]) ** 2, axis=1)))
        ),
        "max_penetration_m": ro.max_penetration,
        "min_distance_m": ro.min_distance,
        "contact_steps": int(ro.contacts),
        "clipped_steps": int(ro.clipped_steps),
        "max_feedback_torque_nm": float(np.max(np.abs(ro.tau - ro.tau_ff)[sl])),
        "kp": kp,
        "kd": kd,
    }
    if settle > 0:
        metrics["settled_position_error_m"] = float(np.linalg.norm(ee_sim[-1, :2] - goal))
    return ro, metrics


def audit(plan: Plan, model: ReachModel) -> ClearanceReport:
    """Coal clearance audit of every link against every box, 10 samples per plan interval."""
    return audit_plan(plan, model.bodies, model.obstacles, factor=AUDIT_FACTOR)


def evaluate(
    plan: Plan, scenario: Scenario, model: ReachModel
) -> tuple[dict, TorqueRollout | None]:
    """Audit a plan and, when it solved, replay it in MuJoCo.

    Returns:
        (report, rollout): ``report`` has ``min_clearance_m`` (Coal audit) and ``audit`` (its
        dict), plus ``sim`` (the :func:`replay` metrics) for a solved plan; ``rollout`` is the
        MuJoCo rollout or None.
    """
    model.check(scenario)
    a = audit(plan, model)
    report = {"min_clearance_m": a.min_distance, "audit": a.to_dict()}
    rollout = None
    if plan.success:
        rollout, report["sim"] = replay(plan, scenario, model)
    return report, rollout


def validate(plan: Plan, scenario: Scenario, model: ReachModel) -> dict:
    """The task contract's check: the :func:`evaluate` report (JSON-serialisable)."""
    return evaluate(plan, scenario, model)[0]
