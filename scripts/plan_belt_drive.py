"""Plan the belt routing for a layout, replay it in MuJoCo and write plan, report and plots."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from tasks.belt_drive import build
from toolkit.belt_scene import LAYOUTS, get_layout
from toolkit.complementarity import Homotopy
from toolkit.errors import InfeasibleError
from toolkit.sim.belt import replay_gripper_path, spread_routing_path
from toolkit.solve import SolveOptions, solve


def _write_json(path: Path, obj: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(obj, indent=2, default=float))
    os.replace(tmp, path)


def _plots(path: Path, times, hands, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for h in range(hands.shape[1]):
        ax[0].plot(hands[:, h, 0], hands[:, h, 1], label=f"hand {h}")
        ax[1].plot(times, hands[:, h, 2], label=f"hand {h} z")
    ax[0].set_aspect("equal")
    ax[0].set_xlabel("x [m]")
    ax[0].set_ylabel("y [m]")
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("z [m]")
    ax[0].legend()
    fig.suptitle(title)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=80)
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--layout", default="nominal", choices=sorted(LAYOUTS))
    ap.add_argument("--out", default=None)
    ap.add_argument("--max-iter", type=int, default=300)
    ap.add_argument(
        "--fallback-scripted",
        action="store_true",
        help="if the plan does not solve, replay the hand-scripted routing (labelled as such)",
    )
    args = ap.parse_args(argv)
    lay = get_layout(args.layout)
    out = Path(args.out or f"out/belt_drive/{lay.name}")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    report: dict = {"task": "belt_drive", "scenario": lay.name, "layout": lay.to_dict()}
    try:
        task = build(lay)
    except InfeasibleError as err:
        report.update(status="infeasible", message=str(err), solve_time_s=0.0)
        _write_json(out / "report.json", report)
        print(f"{lay.name}: infeasible: {err}")
        return 2
    opts = SolveOptions(
        homotopy=Homotopy(delta0=1e-2, factor=0.1, delta_min=1e-8, tol=1e-6),
        ipopt={"max_iter": args.max_iter, "print_level": 0},
    )
    plan = solve(task.problem, opts, guess=task.guess, signals={"goal": task.goal})
    plan.meta.update(layout=lay.to_dict(), keypoint_params=task.params.to_dict())
    plan.save(out / "plan.npz")
    st = plan.stats
    report.update(
        status=plan.status,
        solve_time_s=st.get("solve_time_s"),
        iterations=st.get("iterations"),
        homotopy_steps=st.get("homotopy_steps"),
        max_dynamics_defect=st.get("max_dynamics_defect"),
        max_complementarity_residual=st.get("max_complementarity_residual"),
        keypoint_params=task.params.to_dict(),
    )
    if plan.success:
        times = plan.t()
        hands = np.stack([plan.x("hand_a"), plan.x("hand_b")], axis=1)
        source = "plan"
    elif args.fallback_scripted:
        times, hands, _, _ = spread_routing_path(lay)
        source = "scripted (the plan did not solve)"
    else:
        times = hands = None
        source = None
    if hands is not None:
        rel = float(times[-1])
        times = np.append(times, rel + 0.2)
        hands = np.concatenate([hands, hands[-1:]], axis=0)
        rep = replay_gripper_path(lay, times, hands, rel, task.grasp_vertices)
        report["sim"] = rep.to_dict() | {"path_source": source}
        _plots(out / "plots.png", times, hands, f"belt_drive {lay.name}: hand paths ({source})")
    report["wall_time_s"] = time.time() - t0
    report["playback"] = "not written: toolkit.viz not wired to the belt scene yet"
    _write_json(out / "report.json", report)
    sim = report.get("sim", {})
    print(
        f"{lay.name}: plan {plan.status}, sim ({source}): success={sim.get('success')} "
        f"wrap={sim.get('wrap_angle_deg')} ratio={sim.get('transmission_ratio')} "
        f"({report['wall_time_s']:.1f} s) -> {out}"
    )
    return 0 if plan.success and sim.get("success") else 1


if __name__ == "__main__":
    sys.exit(main())
