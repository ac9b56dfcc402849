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


def _series(model: ReachModel, plan: Plan, ro: TorqueRollout | None) -> dict:
    """Panels of plots.png: joints, torques, planned clearances, MuJoCo distances."""
    t = plan.t()
    clear = np.array([model.clearances(q) for q in plan.x("q")])  # (K, links x boxes)
    names = [f"{lk.name}|{ob}" for lk in model.links for ob in model.boxes]
    series = {
        "q [rad]": {"plan": (t, plan.x("q"))},
        "tau [N m]": {"plan": (t[1:], plan.u("tau"))},
        "planned clearance [m]": {n: (t, clear[:, k]) for k, n in enumerate(names)},
    }
    if ro is not None:
        series["q [rad]"]["mujoco"] = (ro.t, ro.qpos)
        series["tau [N m]"]["mujoco (ff + PD)"] = (ro.t, ro.tau)
        series["MuJoCo distance [m]"] = {key: (ro.t, d) for key, d in ro.pair_distance.items()}
    return series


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
                  ro: TorqueRollout | None) -> None:  # fmt: skip
    """Write plan.npz, report.json, playback.html and plots.png into ``out``."""
    from toolkit.viz.plots import plot_time_series

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plan.meta.update(task="reach", scenario=scenario.name)
    plan.save(out / "plan.npz")
    write_json(out / "report.json", report)
    write_playback(out / "playback.html", scenario, model, plan, ro)
    hom = plan.stats.get("homotopy_log") or []
    kwargs = {}
    if len(hom) > 1 and plan.stats.get("homotopy_steps"):  # one step or no pairs: no panel
        kwargs = {"residuals": [h.get("residual", np.nan) for h in hom],
                  "deltas": [h["delta"] for h in hom], "residual_tol": 1e-6}  # fmt: skip
    plot_time_series(out / "plots.png", _series(model, plan, ro), plan.t(), steps=("tau [N m]",),
                     title=f"reach ({scenario.formulation})", **kwargs)  # fmt: skip
