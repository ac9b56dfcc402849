"""Outputs of a reach run: report.json, plan.npz, an animated playback.html and plots.png."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tasks.reach.model import ReachModel, ee_positions
from tasks.reach.scenarios import Scenario
from toolkit.fileio import write_json
from toolkit.plan import Plan
from toolkit.sim.torque_replay import TorqueRollout

FILES = ("plan.npz", "report.json", "playback.html", "plots.png")


def make_report(scenario: Scenario, model: ReachModel, plan: Plan, checks: dict) -> dict:
    """The run's report: solver figures, the audit and (for a solved plan) the MuJoCo replay.

    Args:
        scenario: the reach.
        model: its model.
        plan: the plan.
        checks: :func:`tasks.reach.validate.evaluate` report (``min_clearance_m``, ``audit``,
            ``sim``).
    """
    st = plan.stats
    report = {
        "task": "reach",
        "scenario": scenario.name,
        "formulation": scenario.formulation,
        "status": plan.status,
        "solve_time_s": st.get("total_solve_time_s", st["solve_time_s"]),
        "build_time_s": st["build_time_s"],
        "iterations": st["iterations"],
        "homotopy_steps": st["homotopy_steps"],
        "max_dynamics_defect": st["max_dynamics_defect"],
        "max_complementarity_residual": st["max_complementarity_residual"],
        "min_clearance_m": checks["min_clearance_m"],
        "objective": st["objective"],
        "start_xy": model.ee_xy(scenario.q_start).tolist(),
        "goal_xy": list(scenario.goal),
        "planned_margin_m": scenario.margin,
        "audit": checks["audit"],
    }
    if "sim" in checks:
        report["sim"] = checks["sim"]
    return report


def write_playback(path: Path, scenario: Scenario, model: ReachModel, plan: Plan,
                   ro: TorqueRollout | None) -> None:  # fmt: skip
    """Animated meshcat HTML: the plan, the MuJoCo replay, A, B and the planned path."""
    from toolkit.viz.animate import BodyTrajectory, Marker, write_animation_html
    from toolkit.viz.scene import load_scene

    scene = load_scene(model.mj_model)
    t = plan.t()
    ee_plan = ee_positions(model.mj_model, plan.x("q"))
    start = model.ee_xy(scenario.q_start)
    markers = [
        Marker(
            "A_B",
            np.array([[*start, 0.1], [*scenario.goal, 0.1]]),
            color=(0.1, 0.7, 0.2),
            radius=0.015,
        ),  # fmt: skip
        Marker("planned_path", ee_plan, kind="line", color=(0.2, 0.4, 0.9), radius=0.003),
    ]
    trajs = [BodyTrajectory.from_qpos(scene, t, plan.x("q"), name="plan")]
    if ro is not None:
        k = slice(None, None, 10)
        trajs.insert(0, BodyTrajectory.from_qpos(scene, ro.t[k], ro.qpos[k], name="mujoco"))
    legend = [
        (f"{'MuJoCo replay' if ro is not None else 'plan'} (solid, model colours)", (0.6, 0.6, 0.6))
    ]
    if ro is not None:
        legend.append(("plan (ghost)", (0.55, 0.55, 0.55)))
    legend += [
        ("start A and goal B", (0.1, 0.7, 0.2)),
        ("planned end-effector path", (0.2, 0.4, 0.9)),
    ]
    write_animation_html(
        path, scene, trajs, markers, legend=legend, title=f"reach: {scenario.name}"
    )


def write_outputs(out: Path, scenario: Scenario, model: ReachModel, plan: Plan, report: dict,
                  ro: TorqueRollout | None, html: bool = True) -> list[str]:  # fmt: skip
    """Write plan.npz, report.json, playback.html (unless ``html`` False) and plots.png.

    Returns:
        The names of the files written.
    """
    from tasks.reach.figure import write_plots

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plan.meta.update(task="reach", scenario=scenario.name)
    plan.save(out / "plan.npz")
    write_json(out / "report.json", report)
    files = ["plan.npz", "report.json"]
    if html:
        write_playback(out / "playback.html", scenario, model, plan, ro)
        files.append("playback.html")
    title = f"reach: {scenario.name} ({scenario.formulation}, {plan.status})"
    write_plots(out / "plots.png", scenario, model, plan, ro, title=title)
    return [*files, "plots.png"]
