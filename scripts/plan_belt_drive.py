"""Plan the belt routing for a layout, replay it in MuJoCo, write plan, report, playback, plots."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tasks.belt_drive.outputs import plot_belt_plan, write_belt_playback
from tasks.belt_drive.problem import (
    audit_hands,
    build,
    hand_path,
    keypoint_agreement,
    keypoint_path,
)
from tasks.belt_drive.scene import LAYOUTS, get_layout
from tasks.belt_drive.sim import replay_gripper_path, spread_routing_path
from toolkit.complementarity import Homotopy
from toolkit.errors import InfeasibleError
from toolkit.fileio import write_json  # noqa: E402
from toolkit.solve import SolveOptions, solve

#: Plan acceptance: complementarity residual and dynamics defect at most this.
TOL = 1e-6
#: Hold after the release before the replay's settling starts [s].
HOLD = 0.2


def solve_options(max_iter: int = 400) -> SolveOptions:
    """The options the belt plan is solved with (δ 1e-2 → 1e-8, dual warm starts)."""
    return SolveOptions(
        homotopy=Homotopy(delta0=1e-2, factor=0.1, delta_min=1e-8, tol=TOL),
        # pinned: the plans were validated with Ipopt's monotone barrier update; "adaptive"
        # solved the nominal and far layouts faster but stalled on the near one
        ipopt={"max_iter": max_iter, "print_level": 0, "mu_strategy": "monotone"},
        warm_start_duals=True,
    )


def _forces(task, plan) -> dict:
    """Largest tension, table and pulley force over time [N] (model units: keypoint weights)."""
    W = task.force_unit
    t = plan.t_intervals()
    out = {}
    for key, label in (("f_el", "belt tension"), ("f_z", "table"), ("f_n", "pulley")):
        v = np.vstack([plan.y(f"{key}_{ph}", ph) for ph in plan.phases])
        out[label] = (t, W * v)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--layout", default="nominal", choices=sorted(LAYOUTS))
    ap.add_argument("--out", default=None, help="output folder (default out/belt_drive/LAYOUT)")
    ap.add_argument("--max-iter", type=int, default=400, help="Ipopt iterations per δ step")
    ap.add_argument(
        "--fallback-scripted",
        action="store_true",
        help="if the plan does not solve, replay the hand-scripted routing (labelled as such)",
    )
    ap.add_argument("--png", action="store_true", help="also render playback.html to PNG")
    args = ap.parse_args(argv)
    lay = get_layout(args.layout)
    out = Path(args.out or f"out/belt_drive/{lay.name}")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    report: dict = {"task": "belt_drive", "scenario": lay.name, "layout": lay.to_dict()}
    try:
        task = build(lay)
    except InfeasibleError as err:
        report.update(status="infeasible", message=str(err), solve_time_s=0.0, sim=None)
        report["wall_time_s"] = time.time() - t0
        write_json(out / "report.json", report)
        print(f"{lay.name}: infeasible: {err}")
        return 2
    plan = solve(task.problem, solve_options(args.max_iter), guess=task.guess, signals=task.signals)
    plan.meta.update(
        task="belt_drive",
        layout=lay.to_dict(),
        keypoint_params=task.params.to_dict(),
        keypoint_vertices=task.keypoint_vertices,
        grasp_vertices=list(task.grasp_vertices),
    )
    plan.save(out / "plan.npz")
    st = plan.stats
    times, hands = hand_path(plan)
    keys = keypoint_path(task, plan)
    audit = audit_hands(lay, times, hands, factor=10)
    accepted = (
        plan.success
        and st["max_complementarity_residual"] <= TOL
        and st["max_dynamics_defect"] <= TOL
        and audit.ok
    )
    report.update(
        status=plan.status,
        accepted=bool(accepted),
        solve_time_s=st.get("solve_time_s"),
        build_time_s=st.get("build_time_s"),
        iterations=st.get("iterations"),
        homotopy_steps=st.get("homotopy_steps"),
        final_delta=st.get("final_delta"),
        objective=st.get("objective"),
        max_dynamics_defect=st.get("max_dynamics_defect"),
        max_complementarity_residual=st.get("max_complementarity_residual"),
        max_constraint_violation=st.get("max_constraint_violation"),
        min_clearance_m=audit.min_distance,
        clearance=audit.to_dict() | {"what": "hand spheres vs pulley cores and flanges (Coal)"},
        keypoint_params=task.params.to_dict(),
        keypoint_vertices=task.keypoint_vertices,
    )
    if accepted:
        source = "plan"
        r_times, r_hands = times, hands
    elif args.fallback_scripted:
        source = "scripted (the plan was not accepted)"
        r_times, r_hands, _, _ = spread_routing_path(lay, k=task.grasp_vertices[0])
        r_times, r_hands = r_times[:-1], r_hands[:-1]  # the scripted hold is re-added below
    else:
        source = None
    if source is not None:
        rel = float(r_times[-1])
        rt = np.append(r_times, rel + HOLD)
        rh = np.concatenate([r_hands, r_hands[-1:]], axis=0)
        rep = replay_gripper_path(lay, rt, rh, rel, task.grasp_vertices, record_dt=1 / 30)
        report["sim"] = rep.to_dict() | {"path_source": source, "release_time_s": rel}
        if accepted:
            report["model_vs_sim"] = keypoint_agreement(task, times, keys, rep.recording)
        label = "plan" if accepted else "scripted"
        write_belt_playback(
            out / "playback.html", lay, task.grasp_vertices, rep.recording,
            times if accepted else r_times, keys if accepted else None,
            hands if accepted else r_hands, label,
        )  # fmt: skip
        report["playback"] = str(out / "playback.html")
        if args.png:
            from toolkit.viz import render_html_to_png

            render_html_to_png(out / "playback.html", out / "playback.png", budget_ms=3500)
    else:
        report["sim"] = None
    plot_belt_plan(
        out / "plots.png", lay, times, hands, keys, _forces(task, plan),
        f"belt_drive {lay.name}: keypoint plan ({plan.status})",
    )  # fmt: skip
    report["wall_time_s"] = time.time() - t0
    write_json(out / "report.json", report)
    sim = report.get("sim") or {}
    print(
        f"{lay.name}: plan {plan.status} (residual {st['max_complementarity_residual']:.1e}, "
        f"defect {st['max_dynamics_defect']:.1e}, clearance {audit.min_distance * 1e3:.1f} mm, "
        f"{st['solve_time_s']:.1f} s); sim ({source}): success={sim.get('success')} "
        f"wrap={np.round(sim.get('wrap_angle_deg', []), 1).tolist()} "
        f"ratio={sim.get('transmission_ratio')} ({report['wall_time_s']:.1f} s) -> {out}"
    )
    return 0 if accepted and sim.get("success") else 1


if __name__ == "__main__":
    sys.exit(main())
