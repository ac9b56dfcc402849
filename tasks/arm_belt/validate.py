"""Validation of an arm-belt plan: the arms run it in MuJoCo, release, retract; the drive turns."""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from tasks.arm_belt.execute import HOLD_S, RETRACT_S, Controller, arm_paths
from tasks.arm_belt.model import ArmBeltModel
from tasks.arm_belt.scenarios import Scenario
from tasks.arm_belt.solve import check, clearance_kept, clearances, joint_paths, plan_reference
from tasks.belt_drive import (
    MAX_LENGTH_STRETCH,
    MAX_RATIO_ERROR,
    MIN_WRAP_DEG,
    RETRACT_FORCE,
    drive_test,
    stretch,
)
from toolkit.errors import ProblemError, SimulationError
from toolkit.plan import Plan

#: Largest grasp tracking error of a routed execution [m].
MAX_TRACKING_M = 5e-3
#: Largest joint-limit overshoot of an execution [rad].
MAX_LIMIT_RAD = 1e-3


class Recorder:
    """Samples body poses every ``period`` seconds of simulated time (None: nothing)."""

    def __init__(self, mj: mujoco.MjModel, period: float | None):
        self.mj, self.period, self.next = mj, period, 0.0
        self.t, self.xpos, self.xquat, self.flex = [], [], [], []

    def __call__(self, d: mujoco.MjData) -> None:
        """Record the state if a period has passed since the last sample."""
        if self.period is None or d.time < self.next - 1e-9:
            return
        self.t.append(float(d.time))
        self.xpos.append(d.xpos.copy())
        self.xquat.append(d.xquat.copy())
        self.flex.append(d.flexvert_xpos.copy())
        self.next = d.time + self.period

    def result(self) -> dict | None:
        """Times, body poses, belt vertices and body names, or None."""
        if self.period is None:
            return None
        names = [self.mj.body(i).name for i in range(self.mj.nbody)]
        arrays = {"times": self.t, "xpos": self.xpos, "xquat": self.xquat, "belt": self.flex}
        return {k: np.array(v) for k, v in arrays.items()} | {"body_names": names}


def _start(mj, d, model: ArmBeltModel, Qs) -> list[int]:
    """Arms at the plan's first node, the tensioner retracted, both grasps switched on."""
    for arm, Q in zip(model.arms, Qs, strict=True):
        for n, q in zip(arm.joints, Q[0], strict=True):
            d.qpos[mj.jnt_qposadr[mj.joint(f"{arm.name}_{n}").id]] = q
    d.ctrl[mj.actuator("tensioner").id] = RETRACT_FORCE
    mujoco.mj_forward(mj, d)
    eqs = [mj.eq(f"{arm.name}_grasp").id for arm in model.arms]
    d.eq_active[eqs] = 1
    return eqs


def _carry(mj, d, model, ref, eqs, rec) -> tuple[float, float]:
    """Step through the plan, release, hold and retract; (max edge, length stretch)."""
    T = float(ref.times[-1])
    end = T + HOLD_S + RETRACT_S
    es_max = ls_max = 0.0
    while d.time < end - 1e-9:
        if d.time >= T and d.eq_active[eqs[0]]:
            d.eq_active[eqs] = 0
        mujoco.mj_step(mj, d)
        rec(d)
        es, ls = stretch(model.belt, d)
        es_max, ls_max = max(es_max, es), max(ls_max, ls)
        if not np.all(np.isfinite(d.qpos)):
            raise SimulationError(f"the arm-belt simulation diverged at t = {d.time:.3f} s")
    return es_max, ls_max


def _belt_entry(model: ArmBeltModel, drv: dict, stretch: tuple[float, float], t: float) -> dict:
    exp = model.belt.expected_ratio
    err = abs(drv["ratio"] / exp - 1.0)
    ok = drv["on_both"] and drv["stays"] and min(drv["wrap0"]) >= MIN_WRAP_DEG
    ok = ok and err <= MAX_RATIO_ERROR and stretch[1] <= MAX_LENGTH_STRETCH
    return {"wrap_angle_deg": drv["wrap0"], "wrap_angle_after_revolution_deg": drv["wrap1"],
            "on_both_pulleys": bool(drv["on_both"]), "stays_on": bool(drv["stays"]),
            "transmission_ratio": drv["ratio"], "expected_ratio": exp, "ratio_error": float(err),
            "center_distance_m": drv["center"], "max_edge_stretch": stretch[0],
            "max_length_stretch": stretch[1], "turned_deg": math.degrees(drv["turned"]),
            "sim_time_s": t, "success": bool(ok)}  # fmt: skip


def execute(plan: Plan, scenario: Scenario, model: ArmBeltModel, record_dt: float | None = None):
    """Run a joint plan in MuJoCo: carry, release, retract, then the belt drive's test.

    Returns:
        (report, recording): the report holds ``sim`` (the belt's checks) and ``arms`` (the
        arms' checks); the recording is None without ``record_dt``.

    Raises:
        ProblemError: Not a solved arm-belt joint plan, or a model of another scenario.
        SimulationError: The simulation diverged or an arm has no retract pose.
    """
    check(scenario, model)
    ref = plan_reference(plan)
    Qs = joint_paths(plan, model)
    Vs = [plan.x(f"v_{a.name}") for a in model.arms]
    As = [plan.u(f"a_{a.name}") for a in model.arms]
    paths = arm_paths(model, ref, Qs, Vs, As)
    mj = model.compile(ref.grasp_vertices)
    d = mujoco.MjData(mj)
    eqs = _start(mj, d, model, Qs)
    ctl = Controller(mj, model, paths, ref, eqs)
    rec = Recorder(mj, record_dt)
    rec(d)
    c0 = time.process_time()
    mujoco.set_mjcb_control(ctl)
    try:
        stretch = _carry(mj, d, model, ref, eqs, rec)
        drv = drive_test(model.belt, mj, d, scenario.settle_time,
                                    scenario.revolutions, rec)  # fmt: skip
    finally:
        mujoco.set_mjcb_control(None)
    w = ctl.watch
    sim = _belt_entry(model, drv, stretch, float(d.time))
    low = clearances(model, Qs)
    arms = {
        "arm_collisions": int(w.arm_collisions),
        "collision_pairs": w.collision_pairs,
        "min_link_clearance_m": min(low.values()),
        "min_arm_arm_clearance_m": low["arm_arm"],
        "min_obstacle_clearance_m": low["obstacles"],
        "clearance_kept": clearance_kept(model, low),
        "clearance_source": "Coal on the planned nodes (pairs beyond 3 cm not measured)",
        "max_joint_limit_violation_rad": w.max_joint_limit_violation_rad,
        "max_torque_ratio": w.max_torque_ratio,
        "max_grasp_tracking_error_m": w.max_grasp_tracking_error_m,
        "max_grasp_vertex_gap_m": w.max_grasp_vertex_gap_m,
        "belt_arm_contacts": int(w.belt_arm_contacts),
        "steps": int(w.steps),
        "sim_cpu_s": time.process_time() - c0,
    }
    arms["ok"] = bool(arms["arm_collisions"] == 0 and arms["clearance_kept"]
                      and arms["max_joint_limit_violation_rad"] <= MAX_LIMIT_RAD
                      and arms["max_torque_ratio"] <= 1.0
                      and arms["max_grasp_tracking_error_m"] <= MAX_TRACKING_M)  # fmt: skip
    return {"sim": sim, "arms": arms, "routed": bool(sim["success"] and arms["ok"])}, rec.result()


def validate(plan: Plan, scenario: Scenario, model: ArmBeltModel) -> dict:
    """The task contract's check: :func:`execute` without recording (the report).

    Raises:
        ProblemError: The plan is not a solved arm-belt joint plan.
    """
    if plan.meta.get("stage") != "tracking":
        raise ProblemError(f"arm_belt: no joint plan to execute (stage {plan.meta.get('stage')})")
    return execute(plan, scenario, model)[0]
