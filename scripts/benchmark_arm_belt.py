"""Arm-belt benchmark: two Pandas route the belt on the named layouts and seeded random ones.

Each layout is planned in two stages (the belt routing's hand paths, then both arms' joint
paths on them) and run in MuJoCo under computed-torque control; a success is a solved plan
whose run routes the belt (wrap >= 120 deg on both pulleys after a revolution, ratio within
10 %) with no arm collision, no joint-limit overshoot (<= 1e-3 rad), torques within the
limits, the planned Coal clearances kept (arms 1 cm apart, 2 mm from the pulleys, the
tensioner and the table) and the grasp within 5 mm of its path. Plan CPU time (routing +
joint paths, ``time.process_time``) is recorded beside wall time. Writes the report file
and the page docs/benchmarks/arm_belt.md.

Usage:
    python scripts/benchmark_arm_belt.py [--layouts 10] [--seed 0] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import tasks.arm_belt as arm_belt
from toolkit.errors import ToolkitError
from toolkit.fileio import write_json
from toolkit.provenance import machine, markdown_table, write_page

PAGE = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "arm_belt.md"
#: Plan time target per layout (routing + joint paths) [s], on the idle machine.
PLAN_BUDGET_S = 10.0


def one(scen) -> dict:
    """Plan and run one scenario; its row."""
    b = scen.belt
    row = {"layout": scen.name, "x2": b.x2, "y2": b.y2, "r1": b.r1, "r2": b.r2}
    t0, c0 = time.time(), time.process_time()
    try:
        model = arm_belt.load_model(scen)
        plan = arm_belt.plan(scen, model)
    except ToolkitError as err:
        return row | {"status": "error", "message": str(err), "success": False}
    st, rt = plan.stats, plan.meta.get("routing", {})
    row |= {
        "status": plan.status if plan.meta.get("stage") == "tracking" else "routing_failed",
        "plan_cpu_s": st.get("plan_cpu_s") or rt.get("cpu_s"),
        "plan_wall_s": time.time() - t0,
        "load_cpu_s": time.process_time() - c0 - (st.get("plan_cpu_s") or 0.0),
        "routing_iterations": rt.get("iterations"),
        "routing_hand_radius_m": rt.get("hand_radius_m"),
        "tracking_iterations": st.get("iterations")
        if plan.meta.get("stage") == "tracking"
        else None,
        "rounds": len(st.get("rounds") or []),
    }
    if plan.meta.get("stage") != "tracking":
        return row | {"success": False}
    c1 = time.process_time()
    rep, _ = arm_belt.execute(plan, scen, model)
    sim, arms = rep["sim"], rep["arms"]
    row |= {k: sim[k] for k in ("wrap_angle_deg", "wrap_angle_after_revolution_deg",
                                "transmission_ratio", "expected_ratio", "ratio_error",
                                "stays_on")}  # fmt: skip
    row |= {k: arms[k] for k in ("arm_collisions", "min_link_clearance_m",
                                 "min_arm_arm_clearance_m", "min_obstacle_clearance_m",
                                 "clearance_kept",
                                 "max_joint_limit_violation_rad", "max_torque_ratio",
                                 "max_grasp_tracking_error_m", "belt_arm_contacts")}  # fmt: skip
    row["sim_cpu_s"] = time.process_time() - c1
    row["success"] = bool(row["status"] == "solved" and rep["routed"])
    return row


def run(n: int, seed: int) -> dict:
    """The named scenarios and ``n`` seeded random layouts; counts, medians and rows."""
    named = [arm_belt.SCENARIOS[k] for k in ("nominal", "spread", "off_axis")]
    rows = {"named": [], "random": []}
    for group, scens in (("named", named), ("random", arm_belt.random_scenarios(n, seed))):
        for scen in scens:
            rows[group].append(one(scen))
            r = rows[group][-1]
            print(f"{r['layout']}: {r['status']} plan {r.get('plan_cpu_s') or 0:.1f} s CPU, "
                  f"wrap {r.get('wrap_angle_deg')}, collisions {r.get('arm_collisions')}, "
                  f"success {r['success']}", file=sys.stderr, flush=True)  # fmt: skip
    cpu = [r["plan_cpu_s"] for g in rows.values() for r in g if r.get("plan_cpu_s")]
    return {
        "layouts": n, "seed": seed,
        "named_successes": sum(r["success"] for r in rows["named"]),
        "random_successes": sum(r["success"] for r in rows["random"]),
        "under_budget": sum(c < PLAN_BUDGET_S for c in cpu),
        "median_plan_cpu_s": float(np.median(cpu)) if cpu else None,
        "target": "named 3 of 3, random >= 8 of 10 routed with the arm conditions; plan < 10 s",
        "rows": rows,
    }  # fmt: skip


def _f(x, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def _mm(x) -> str:
    return "-" if x is None else f"{1e3 * x:.1f}"


def _cells(r: dict) -> tuple:
    """One table row of a layout's figures."""
    wrap = r.get("wrap_angle_after_revolution_deg")
    wraps = " / ".join(f"{w:.0f}" for w in wrap) if wrap else "-"
    its = f"{r.get('routing_iterations')} / {r.get('tracking_iterations')}"
    return (r["layout"], f"{r['x2']:.3f}, {r['y2']:.3f}", f"{r['r1']:.3f} / {r['r2']:.3f}",
            r["status"], _f(r.get("plan_cpu_s"), ".1f"), _f(r.get("plan_wall_s"), ".1f"), its,
            _mm(r.get("routing_hand_radius_m")), wraps, _f(r.get("ratio_error"), ".1%"),
            r.get("arm_collisions"),
            f"{_mm(r.get('min_arm_arm_clearance_m'))} / {_mm(r.get('min_obstacle_clearance_m'))}",
            _f(r.get("max_joint_limit_violation_rad"), ".1e"), _f(r.get("max_torque_ratio"), ".2f"),
            _mm(r.get("max_grasp_tracking_error_m")), r.get("belt_arm_contacts"),
            r["success"])  # fmt: skip


def _table(rows: list) -> str:
    out = [_cells(r) for r in rows]
    head = ("layout", "pulley 2 x, y [m]", "r1 / r2 [m]", "plan status", "plan CPU [s]",
            "plan wall [s]", "iterations (routing / joints)", "routing hand radius [mm]",
            "wrap after 1 rev [deg]", "ratio error", "arm collisions [steps]",
            "planned clearance arm-arm / obstacles [mm]", "joint-limit overshoot [rad]",
            "torque / limit",
            "grasp tracking [mm]", "belt-arm contacts [steps]", "routed")  # fmt: skip
    return markdown_table(head, out)


def page_sections(result: dict) -> list[tuple[str, str]]:
    """The page: the summary and one table for the named, one for the random layouts."""
    n = result["layouts"]
    summary = (
        f"Two-stage plan (belt routing, then joint-space tracking of its hand paths), run in "
        f"MuJoCo with computed-torque control. Named layouts routed with the arm conditions: "
        f"**{result['named_successes']} of 3**; random layouts (seed {result['seed']}): "
        f"**{result['random_successes']} of {n}**. Plans under {PLAN_BUDGET_S:.0f} s CPU: "
        f"{result['under_budget']} of {n + 3}; median plan CPU "
        f"{_f(result['median_plan_cpu_s'], '.1f')} s (the machine was shared: see the load "
        f"above; wall times are noisier than CPU times)."
    )
    return [("Summary", summary), ("Named layouts", _table(result["rows"]["named"])),
            ("Random layouts", _table(result["rows"]["random"]))]  # fmt: skip


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--layouts", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="out/arm_belt/benchmark.json", help="report file")
    ap.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    a = ap.parse_args()
    if a.layouts < 0:
        print(f"error: --layouts must be >= 0, got {a.layouts}", file=sys.stderr)
        sys.exit(2)
    started = machine()
    result = run(a.layouts, a.seed)
    write_json(Path(a.out), result)
    if not a.no_page:
        write_page(a.page, "Arm belt: two Pandas route the belt", None, page_sections(result),
                   program="python scripts/benchmark_arm_belt.py", started=started)  # fmt: skip
    print(json.dumps({k: v for k, v in result.items() if k != "rows"}, indent=2))
