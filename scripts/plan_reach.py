"""Plan the 3-link arm reach around two boxes, replay it in MuJoCo, write report/plan/HTML/plots."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MUJOCO_GL", "egl")

from tasks.reach import problem as reach  # noqa: E402
from toolkit.fileio import write_json  # noqa: E402
from toolkit.geometry.audit import audit_plan  # noqa: E402
from toolkit.viz.animate import BodyTrajectory, Marker, write_animation_html  # noqa: E402
from toolkit.viz.plots import plot_time_series  # noqa: E402
from toolkit.viz.scene import load_scene  # noqa: E402


def plan_and_check(formulation: str, scenario: str = "two_boxes", progress=None) -> dict:
    """Solve, audit and replay; return the pieces (setup, plan, audit, rollout, report)."""
    setup = reach.build(scenario)
    plan, solve_time = reach.solve(setup, formulation, progress)
    st = plan.stats
    audit = audit_plan(plan, setup.bodies, setup.obstacles, factor=10)
    report = {
        "task": "reach",
        "scenario": scenario,
        "formulation": formulation,
        "status": plan.status,
        "solve_time_s": solve_time,
        "build_time_s": st["build_time_s"],
        "iterations": st["iterations"],
        "homotopy_steps": st["homotopy_steps"],
        "max_dynamics_defect": st["max_dynamics_defect"],
        "max_complementarity_residual": st["max_complementarity_residual"],
        "min_clearance_m": audit.min_distance,
        "objective": st["objective"],
        "start_xy": setup.start_xy.tolist(),
        "goal_xy": list(setup.scenario.goal),
        "planned_margin_m": setup.scenario.margin,
        "audit": audit.to_dict(),
    }
    rollout = None
    if plan.success:
        rollout, sim = reach.replay(setup, plan)
        report["sim"] = sim
    return {"setup": setup, "plan": plan, "audit": audit, "rollout": rollout, "report": report}


def write_outputs(res: dict, out: Path) -> None:
    """plan.npz, report.json, playback.html, plots.png."""
    setup, plan, ro = res["setup"], res["plan"], res["rollout"]
    out.mkdir(parents=True, exist_ok=True)
    plan.meta.update(task="reach", scenario=setup.scenario.name)
    plan.save(out / "plan.npz")
    write_json(out / "report.json", res["report"])
    scene = load_scene(setup.mj_model)
    t = plan.t()
    ee_plan = reach.ee_positions(setup.mj_model, plan.x("q"))
    markers = [
        Marker(
            "A_B",
            np.array([[*setup.start_xy, 0.1], [*setup.scenario.goal, 0.1]]),
            color=(0.1, 0.7, 0.2),
            radius=0.015,
        ),  # fmt: skip
        Marker("planned_path", ee_plan, kind="line", color=(0.2, 0.4, 0.9), radius=0.003),
    ]
    trajs = [BodyTrajectory.from_qpos(scene, t, plan.x("q"), name="plan")]
    clear = np.array([setup.clearances(q) for q in plan.x("q")])  # (K, links x boxes)
    series = {
        "q [rad]": {"plan": (t, plan.x("q"))},
        "tau [N m]": {"plan": (t[1:], plan.u("tau"))},
        "planned clearance [m]": {
            f"{lk.name}|{ob}": (t, clear[:, k])
            for k, (lk, ob) in enumerate((lk, ob) for lk in setup.links for ob in setup.boxes)
        },
    }
    if ro is not None:
        k = slice(None, None, 10)
        trajs.insert(0, BodyTrajectory.from_qpos(scene, ro.t[k], ro.qpos[k], name="mujoco"))
        series["q [rad]"]["mujoco"] = (ro.t, ro.qpos)
        series["tau [N m]"]["mujoco (ff + PD)"] = (ro.t, ro.tau)
        series["MuJoCo distance [m]"] = {key: (ro.t, d) for key, d in ro.pair_distance.items()}
    write_animation_html(out / "playback.html", scene, trajs, markers)
    hom = plan.stats.get("homotopy_log") or []
    kwargs = {}
    if hom and plan.stats.get("homotopy_steps"):  # no pairs: no residual panel
        kwargs = {"residuals": [h.get("residual", np.nan) for h in hom],
                  "deltas": [h["delta"] for h in hom], "residual_tol": 1e-6}  # fmt: skip
    plot_time_series(out / "plots.png", series, t, steps=("tau [N m]",),
                     title=f"reach ({res['report']['formulation']})", **kwargs)  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--formulation", choices=reach.FORMULATIONS, default="signed_distance")
    ap.add_argument("--scenario", choices=list(reach.SCENARIOS), default="two_boxes")
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "reach")
    args = ap.parse_args(argv)

    def progress(e):
        res = e.get("residual", 0.0)
        print(f"  homotopy step {e['step']}: delta {e['delta']:.1e} {e['status']} "
              f"({e['iterations']} it, {e['time_s']:.2f} s, residual {res:.1e})")  # fmt: skip

    t0 = time.perf_counter()
    res = plan_and_check(args.formulation, args.scenario, progress)
    write_outputs(res, args.out)
    r = res["report"]
    sim = r.get("sim", {})
    print(
        f"reach/{r['scenario']} ({r['formulation']}): {r['status']} in {r['solve_time_s']:.2f} s, "
        f"{r['iterations']} iterations, {r['homotopy_steps']} homotopy steps"
    )
    print(
        f"  dynamics defect {r['max_dynamics_defect']:.1e}, complementarity "
        f"{r['max_complementarity_residual']:.1e}, "
        f"audit min clearance {r['min_clearance_m'] * 1e3:.2f} mm"
    )
    if sim:
        print(
            f"  MuJoCo: final ee error {sim['final_position_error_m'] * 1e3:.2f} mm, RMS "
            f"{sim['rms_position_error_m'] * 1e3:.2f} mm, "
            f"penetration {sim['max_penetration_m'] * 1e3:.2f} mm, "
            f"min distance {sim['min_distance_m'] * 1e3:.2f} mm, contacts {sim['contact_steps']}"
        )
    print(
        f"  wrote {args.out}/{{plan.npz, report.json, playback.html, plots.png}} "
        f"({time.perf_counter() - t0:.1f} s total)"
    )
    return 0 if r["status"] == "solved" else 1


if __name__ == "__main__":
    sys.exit(main())
