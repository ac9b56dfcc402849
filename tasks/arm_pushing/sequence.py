"""Mode sequences: the point pusher's slider-level plan, the arm carried along it through IK."""

from __future__ import annotations

import time

import numpy as np

from tasks.arm_pushing.clearance import ClearancePair, distances
from tasks.arm_pushing.ik import ToolIK
from tasks.arm_pushing.model import ArmPushingModel
from tasks.arm_pushing.path import JointPath
from tasks.arm_pushing.problem import initial_configuration, push_task
from tasks.arm_pushing.scenarios import Scenario
from tasks.pushing import PUSHER_GEOM, plan_with, pusher_reference
from toolkit.plan import Plan

DT = 0.05
"""Time step [s] of the joint path along the slider-level reference."""
TOUCH = 1e-3
"""Penetration [m] of the tool into the slider while not pushing that fails the path (the
approach ends touching the next face, so the smallest distance there is about zero)."""


def plan_sequence(sc: Scenario, model: ArmPushingModel) -> Plan:
    """Plan a mode sequence: slider level (point pusher), then the arm through IK.

    The point pusher's planner solves the sequence (faces, free durations, turn bounds);
    its pusher reference, with the relocation round the corner between faces (2 cm off the
    faces, the slider at rest), is resampled every :data:`DT` and mapped to joint angles by
    the tool IK (tool vertical, tip at the slider's mid-height, posture closest to the
    start's), warm-started point to point. The joint path is kept in the plan's arrays
    (:class:`tasks.arm_pushing.path.JointPath`); its feed-forward force is f_max along the
    pushed face's normal while pushing (the quasi-static push's force on the limit surface).
    ``stats["relocation_clearance_m"]`` is the smallest Coal distance of the tool to the
    slider while it does not push (about zero where the approach reaches the next face); a
    joint path outside the limits or entering the slider by more than :data:`TOUCH` while
    relocating gets the status "arm_path_infeasible".
    """
    t0 = time.perf_counter()
    push = push_task(sc)
    plan = plan_with(push, model.params)
    plan.stats["total_time_s"] = time.perf_counter() - t0
    if not plan.success:
        return plan
    ref = pusher_reference(plan, push, model.params)
    t = np.arange(0.0, ref.t[-1] + 1e-9, DT)
    if t[-1] < ref.t[-1]:
        t = np.r_[t, ref.t[-1]]
    xy = ref.sample(t, "pusher_xy")
    ik = ToolIK(model)
    q0 = initial_configuration(sc, model, ik)
    q = ik.path(np.column_stack([xy, np.full(len(t), model.tip_height)]), q_ref=q0)
    v = np.gradient(q, t, axis=0)
    a = np.diff(v, axis=0) / np.diff(t)[:, None]
    normal = ref.sample(t[1:], "normal") * ref.contact_at(t[1:])[:, None]
    path = JointPath(t, q, v, a, model.params.f_max * normal, ref.sample(t, "slider_pose"))
    path.store(plan)
    free = ~ref.contact_at(t)
    pairs = [ClearancePair(b, "slider") for b in (PUSHER_GEOM, "tool_rod")]
    dist = distances(model, q[free], path.x[free], pairs)
    reloc = float(min(d.min() for d in dist.values())) if free.any() else None
    plan.stats["relocation_clearance_m"] = reloc
    inside = np.all(q >= model.q_lo) and np.all(q <= model.q_hi)
    if not inside or (reloc is not None and reloc < -TOUCH):
        plan.status = "arm_path_infeasible"
    plan.stats["total_time_s"] = time.perf_counter() - t0
    return plan
