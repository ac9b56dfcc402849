"""Outputs of a pushing run: plan metadata, report, meshcat playback HTML (plots: figure.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tasks.pushing.geometry import as_row
from tasks.pushing.model import PushingScene, SliderParams
from tasks.pushing.reference import PushReference
from tasks.pushing.scenarios import Scenario
from tasks.pushing.sim import Rollout
from toolkit.plan import Plan

#: Colours (RGB in [0, 1]) of the plan and the MuJoCo runs, in the playback and plots.png.
COLORS = {
    "plan": (0.58, 0.40, 0.74),
    "open loop": (1.0, 0.5, 0.05),
    "closed loop": (0.17, 0.63, 0.17),
    "goal": (0.85, 0.65, 0.0),
}


def footprint(pose, half_x: float, half_y: float) -> np.ndarray:
    """Corners (4, 2) [m] of the slider's rectangle at a planar pose (x, y, theta)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    local = np.array([[half_x, half_y], [-half_x, half_y], [-half_x, -half_y], [half_x, -half_y]])
    return np.asarray(pose[:2]) + local @ np.array([[c, s], [-s, c]])


def thin(n: int, step: int) -> np.ndarray:
    """Indices 0, step, 2 step, ... and always the last of n samples (n >= 1)."""
    return np.unique(np.r_[np.arange(0, n, step), n - 1])


def write_playback(
    path: Path,
    scene: PushingScene,
    ref: PushReference,
    rollout: Rollout | None,
    closed: Rollout | None = None,
    goal=None,
):
    """Write the MuJoCo rollouts and the plan (translucent ghosts) to one HTML file.

    The closed-loop rollout, if any, moves the opaque scene; the plan and the open-loop
    rollout are ghosts (without a closed loop the open-loop rollout is the opaque one). Each
    has its colour in a key over the view, with the goal footprint and the planned path.
    """
    from toolkit.viz.animate import BodyTrajectory, Marker, write_animation_html

    z_pusher = float(scene.model.body("pusher").pos[2])

    def as_traj(t, pose, pusher, name: str) -> BodyTrajectory:
        poses = {"slider": pose} if pusher is None else {"slider": pose, "pusher": pusher}
        return BodyTrajectory.from_planar(t, poses, {"slider": 0.0, "pusher": z_pusher}, name=name)

    runs = [("plan", as_traj(ref.t, ref.slider_pose, ref.pusher_xy, "plan"))]
    for name, ro in (("open loop", rollout), ("closed loop", closed)):
        if ro is not None:
            label = "mujoco_" + name.replace(" ", "_")
            runs.insert(0, (name, as_traj(ro.t, ro.slider_pose, ro.pusher_xy, label)))
    k = thin(len(ref.t), 5)
    xy = ref.slider_pose[k, :2]
    if len(xy) < 2:  # a line needs two points
        xy = ref.slider_pose[[0, -1], :2]
    path_xyz = np.column_stack([xy, np.full(len(xy), 0.001)])
    markers = [Marker("planned_path", path_xyz, kind="line", radius=0.002, color=COLORS["plan"])]
    first, *ghosts = runs
    what = {"plan": "plan", "open loop": "MuJoCo open loop", "closed loop": "MuJoCo closed loop"}
    slider_rgb = tuple(float(c) for c in scene.model.geom("slider_box").rgba[:3])
    legend = [(f"{what[first[0]]} (solid, model colours)", slider_rgb)]
    legend += [(f"{what[n]} (ghost)", COLORS[n]) for n, _ in ghosts]
    colors = [COLORS[n] for n, _ in ghosts]
    if goal is not None:
        pose = np.repeat(np.asarray(goal, float)[None], 2, axis=0)
        ghosts.append(("goal", as_traj(ref.t[[0, -1]], pose, None, "goal")))
        colors.append(COLORS["goal"])
        corners = footprint(goal, scene.params.half_x, scene.params.half_y)
        outline = np.column_stack([corners, np.full(4, 0.002)])
        markers.append(
            Marker(
                "goal_outline",
                outline,
                kind="line",
                closed=True,
                radius=0.003,
                color=COLORS["goal"],
            )
        )
        legend.append(("goal pose (ghost and outline)", COLORS["goal"]))
    legend.append(("planned slider path", COLORS["plan"]))
    return write_animation_html(
        path,
        scene.to_xml(),
        [first[1], *(tr for _, tr in ghosts)],
        markers,
        ghost_colors=colors,
        legend=legend,
        title="pusher-slider",
    )


def write_estimate(path: Path, log: dict) -> Path:
    """Write the closed loop's slider estimate log (no pickle) atomically to an .npz file.

    Args:
        path: The file (e.g. DIR/estimate.npz).
        log: :meth:`tasks.pushing.estimation.SliderEstimator.arrays`: ``t`` (K,) [s],
            ``estimate``, ``covariance`` (its diagonal), ``truth`` (MuJoCo) and ``measured``
            (the latest frame received), each (K, 3) [m, m, rad].
    """
    from toolkit.fileio import atomic_write

    arrays = {k: np.asarray(v, dtype=float) for k, v in log.items()}
    return atomic_write(path, lambda f: np.savez(f, **arrays))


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


def report(
    plan: Plan,
    task: Scenario,
    calibration: dict | None,
    checks: dict,
    extra: dict | None = None,
) -> dict:
    """The report.json of a run: solve figures, calibration, validation, what was asked.

    The first fields are those of earlier versions; then ``goal``, ``start``,
    ``obstacles`` (rows [x, y, half size] [m]), ``faces``, ``N``, ``durations_s`` (per
    phase, None for a failed solve), ``audit``, whatever ``extra`` holds (the runner
    adds variant, verdict, command line and versions), and last ``ipopt_options`` (per
    solve attempt, the options of every Ipopt instance it ran).
    """
    st = plan.stats
    out = {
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
        "goal": [float(v) for v in task.goal],
        "start": [float(v) for v in task.start],
        "obstacles": [as_row(o) for o in task.obstacles],
        "faces": list(task.faces),
        "N": task.N,
        "durations_s": dict(plan.durations) if plan.durations else None,
        "audit": checks.get("audit"),
    }
    out.update(extra or {})
    out["ipopt_options"] = st.get("ipopt_options_by_attempt")
    return out
