"""Outputs of a pushing run: plan metadata, report, meshcat playback HTML, matplotlib plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tasks.pushing.geometry import as_row
from tasks.pushing.model import PushingScene, SliderParams
from tasks.pushing.reference import PushReference
from tasks.pushing.scenarios import Scenario
from tasks.pushing.sim import Rollout
from toolkit.plan import Plan


def write_playback(
    path: Path,
    scene: PushingScene,
    ref: PushReference,
    rollout: Rollout | None,
    closed: Rollout | None = None,
):
    """Write the MuJoCo rollouts and the plan (translucent ghost) to one HTML file.

    The closed-loop rollout, if any, moves the opaque scene; the plan and the open-loop
    rollout are ghosts (without a closed loop the open-loop rollout is the opaque one).
    """
    from toolkit.viz.animate import BodyTrajectory, Marker, write_animation_html

    z_pusher = float(scene.model.body("pusher").pos[2])
    plan = BodyTrajectory.from_planar(
        ref.t, {"slider": ref.slider_pose, "pusher": ref.pusher_xy},
        {"slider": 0.0, "pusher": z_pusher}, name="plan",
    )  # fmt: skip

    def as_traj(ro: Rollout, name: str) -> BodyTrajectory:
        return BodyTrajectory.from_planar(
            ro.t, {"slider": ro.slider_pose, "pusher": ro.pusher_xy},
            {"slider": 0.0, "pusher": z_pusher}, name=name,
        )  # fmt: skip

    trajs = [plan]
    if rollout is not None:
        trajs = [as_traj(rollout, "mujoco_open_loop"), plan]
    if closed is not None:
        trajs = [as_traj(closed, "mujoco_closed_loop"), *trajs]
    path_line = Marker("planned_path", np.column_stack([ref.slider_pose[:, :2],
                       np.full(len(ref.t), 0.001)])[::5], kind="line", radius=0.002,
                       color=(0.2, 0.6, 0.2))  # fmt: skip
    return write_animation_html(path, scene.to_xml(), trajs, [path_line])


def write_plots(
    path: Path,
    plan,
    task: Scenario,
    ref: PushReference,
    rollout: Rollout | None,
    closed: Rollout | None = None,
    replans=None,
):
    """Plot slider pose (plan, MuJoCo open/closed loop), contact point, forces and residuals.

    Also the slip rates, the homotopy residuals and, with a closed loop, the re-plan times.
    """
    from toolkit.viz.plots import plot_time_series

    t = plan.t()
    x = plan.x("x")
    series = {}
    for i, lab in enumerate(("x [m]", "y [m]", "theta [rad]")):
        curves = {"plan": (t, x[:, i])}
        if rollout is not None:
            curves["MuJoCo open loop"] = (rollout.t, rollout.slider_pose[:, i])
        if closed is not None:
            curves["MuJoCo closed loop"] = (closed.t, closed.slider_pose[:, i])
        series[lab] = curves
    series["contact point s [m]"] = {f: (t, x[:, 3 + i]) for i, f in
                                     enumerate(dict.fromkeys(task.faces))}  # fmt: skip
    ti = plan.t_intervals()
    series["force [N]"] = {"f_n": (ti, plan.u("fn")[:, 0]), "f_t": (ti, plan.u("ft")[:, 0])}
    series["slip rate [m/s]"] = {"ds+": (ti, plan.y("dsp")[:, 0]), "ds-": (ti, plan.y("dsm")[:, 0])}
    log = plan.stats.get("homotopy_log", [])
    res = [e.get("residual", np.nan) for e in log]
    deltas = [e["delta"] for e in log]
    extra = {}
    if replans:
        extra = {"replan_times": [r.t for r in replans],
                 "replan_values": [r.solve_time_s for r in replans]}  # fmt: skip
    return plot_time_series(path, series, residuals=res or None, deltas=deltas or None,
                            residual_tol=1e-6, title=f"pusher-slider: {task.name}",
                            **extra)  # fmt: skip


def plan_meta(task: Scenario, params: SliderParams) -> dict:
    """What a plan file records of its scenario (read back by the playback runner)."""
    return {
        "task": "pusher_slider",
        "scenario": task.name,
        "goal": list(task.goal),
        "obstacles": [as_row(o) for o in task.obstacles],
        "faces": list(task.faces),
        "c": task.c or params.c,
        "mu_pusher": task.mu_pusher or params.mu_pusher,
    }


def report(plan: Plan, task: Scenario, calibration: dict | None, checks: dict) -> dict:
    """The report.json of a run: solve figures, calibration and the validation blocks."""
    st = plan.stats
    return {
        "task": "pusher_slider",
        "scenario": task.name,
        "status": plan.status,
        "solve_time_s": st.get("solve_time_s"),
        "iterations": st.get("iterations"),
        "homotopy_steps": st.get("homotopy_steps"),
        "attempts": st.get("attempts"),
        "max_dynamics_defect": st.get("max_dynamics_defect"),
        "max_complementarity_residual": st.get("max_complementarity_residual"),
        "min_clearance_m": checks["min_clearance_m"],
        "calibration": calibration,
        "sim": checks["sim"],
        "closed_loop": checks["closed_loop"],
    }
