"""Outputs of an arm push: report.json, plan.npz, the meshcat playback and the figure."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from tasks.arm_pushing.model import ArmPushingModel
from tasks.arm_pushing.path import joint_path
from tasks.arm_pushing.scenarios import Scenario
from tasks.arm_pushing.sim import ArmRollout
from tasks.pushing import SLIDER_JOINTS
from toolkit.fileio import write_json
from toolkit.plan import Plan

FILES = ("plan.npz", "report.json", "playback.html", "plots.png")


def make_report(sc: Scenario, model: ArmPushingModel, plan: Plan, checks: dict,
                replan_rate_hz: float | None = None) -> dict:  # fmt: skip
    """The run's report: the point pusher's fields plus the arm's (see the README of #17).

    Args:
        sc: The scenario.
        model: Its model.
        plan: The joint plan.
        checks: The validation's report (audit, sim, closed_loop).
        replan_rate_hz: The closed loop's re-plan rate [Hz] the command line asked for,
            added to ``closed_loop`` as ``replan_rate_hz`` (None: not added).
    """
    st = plan.stats
    closed = checks.get("closed_loop")
    if closed and replan_rate_hz is not None:
        closed = {**closed, "replan_rate_hz": float(replan_rate_hz)}
    return {
        "task": "arm_pushing",
        "scenario": sc.name,
        "status": plan.status
        if (checks.get("audit") or {}).get("passed", True)
        else checks["audit"]["status"],
        "solve_time_s": st.get("solve_time_s"),
        "build_time_s": st.get("build_time_s"),
        "total_time_s": st.get("total_time_s"),
        "total_cpu_s": st.get("total_cpu_s"),
        "iterations": st.get("iterations"),
        "rounds": st.get("rounds"),
        "max_complementarity_residual": st.get("max_complementarity_residual"),
        "max_dynamics_defect": st.get("max_dynamics_defect"),
        "min_clearance_m": checks.get("min_clearance_m"),
        "margin_m": st.get("margin_m", sc.margin),
        "clearance_pairs": st.get("clearance_pairs"),
        "max_planned_torque_ratio": st.get("max_planned_torque_ratio"),
        "torque_rows": st.get("torque_rows"),
        "start": list(sc.start),
        "goal": list(sc.absolute_goal()),
        "obstacles": [list(r) for r in sc.absolute_obstacles()],
        "link_clearance": sc.link_clearance,
        "audit": checks.get("audit"),
        "sim": checks.get("sim"),
        "closed_loop": closed,
    }


def world_qpos(model: ArmPushingModel, slider: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Full MuJoCo qpos rows (T, nq) of slider poses (T, >= 3) and joint angles (T, 7)."""
    m = model.model
    out = np.tile(m.qpos0, (len(q), 1))
    for name, col in zip(SLIDER_JOINTS, (0, 1, None, 2), strict=True):
        if col is not None:
            out[:, m.jnt_qposadr[m.joint(name).id]] = slider[:, col]
    for k, name in enumerate(model.joints):
        out[:, m.jnt_qposadr[m.joint(name).id]] = q[:, k]
    return out


def write_playback(path: Path, sc: Scenario, model: ArmPushingModel, plan: Plan,
                   roll: ArmRollout | None, label: str = "closed loop") -> None:  # fmt: skip
    """Animated meshcat HTML: the arm's meshes, slider, obstacles; MuJoCo run and plan ghost."""
    from toolkit.viz.animate import BodyTrajectory, Marker, write_animation_html
    from toolkit.viz.scene import load_scene

    scene = load_scene(model.model)
    joints = joint_path(plan, sc, model)
    trajs = [BodyTrajectory.from_qpos(scene, joints.t, world_qpos(model, joints.x, joints.q),
                                      name="plan")]  # fmt: skip
    legend = [("plan", (0.6, 0.6, 0.6))]
    if roll is not None:
        k = slice(None, None, 5)
        qp = world_qpos(model, roll.slider_pose[k], roll.q[k])
        trajs.insert(0, BodyTrajectory.from_qpos(scene, roll.t[k], qp, name="mujoco"))
        legend = [(f"MuJoCo, {label} (solid)", (0.6, 0.6, 0.6)), ("plan (ghost)", (0.55,) * 3)]
    goal = np.array([[*sc.absolute_goal()[:2], model.slider_z]])
    markers = [Marker("goal", goal, color=(0.1, 0.7, 0.2), radius=0.012)]
    legend.append(("slider goal", (0.1, 0.7, 0.2)))
    write_animation_html(path, scene, trajs, markers, legend=legend,
                         title=f"arm pushing: {sc.name}")  # fmt: skip


def write_outputs(out: Path, sc: Scenario, model: ArmPushingModel, plan: Plan, report: dict,
                  roll: ArmRollout | None, html: bool = True, replans=None,
                  label: str = "closed loop", runs: dict | None = None,
                  budget_s: float | None = None) -> list[str]:  # fmt: skip
    """Write plan.npz, report.json, playback.html (unless ``html`` False) and plots.png.

    Args:
        out: The folder.
        sc: The scenario.
        model: Its model.
        plan: The joint plan.
        report: The run's report (:func:`make_report`).
        roll: The MuJoCo run the playback shows (None: the plan alone).
        html: Write playback.html.
        replans: The closed loop's re-plan records (their times are plotted), or None.
        label: Which run ``roll`` is ("closed loop", "open loop").
        runs: Every MuJoCo run by name for the figure (None: ``roll`` under ``label``).
        budget_s: The re-plans' time budget [s] (drawn), or None.

    Returns:
        The names of the files written (plots and playback only for a plan with values).
    """
    from tasks.arm_pushing.figure import write_plots

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plan.meta.update(task="arm_pushing", scenario=sc.name)
    plan.save(out / "plan.npz")
    write_json(out / "report.json", report)
    files = ["plan.npz", "report.json"]
    if plan.w is None:
        return files
    if html:
        write_playback(out / "playback.html", sc, model, plan, roll, label)
        files.append("playback.html")
    if runs is None:
        runs = {} if roll is None else {label: roll}
    write_plots(out / "plots.png", sc, model, plan, runs, replans, budget_s,
                title=f"arm pushing: {sc.name} ({report['status']})")  # fmt: skip
    return [*files, "plots.png"]


def mj_version() -> str:
    """MuJoCo's version (for the report)."""
    return mujoco.__version__
