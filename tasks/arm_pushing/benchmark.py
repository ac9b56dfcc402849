"""Benchmark of the arm push: the corridor, seeded random goals, the link-obstacle comparison.

Usage: python scripts/benchmark_arm_pushing.py [--n 20] [--seed 0] [--out out/arm_pushing]
    [--no-budget] [--random-only] [--formulations]
Writes OUT/benchmark.json with every figure and the targets of issue #17, met or missed
(--formulations: OUT/formulations.json, the signed-distance and polytope plans compared).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from tasks.arm_pushing.control import closed_loop_defaults
from tasks.arm_pushing.model import load_model
from tasks.arm_pushing.scenarios import SCENARIOS, random_scenarios, scenario
from tasks.arm_pushing.solve import plan as plan_push
from tasks.arm_pushing.validate import audit, run_closed_loop, run_open_loop
from toolkit.control.realtime import REPLAN_SOLVERS
from toolkit.errors import ToolkitError
from toolkit.fileio import write_json

BUDGET = closed_loop_defaults().deadline.time_budget_s
"""The arm's re-plan time budget [s] (the point pusher's)."""
KEYS = ("final_position_error_m", "final_heading_error_rad", "arm_collisions",
        "min_link_clearance_m", "max_joint_limit_violation_rad", "max_torque_ratio",
        "replans", "replan_time_median_s", "replan_time_max_s", "fallbacks",
        "replans_arm_unsafe", "max_penetration_m", "replan_cpu_time_median_s",
        "replan_cpu_time_max_s", "deadline_misses", "replan_cpu_time_p95_s", "replan_rate_hz",
        "replan_solver", "realtime_solved", "late_commands")  # fmt: skip
DEFAULT = "default"
"""A budget that is the rate's own (:meth:`ClosedLoopOptions.at_rate`)."""


def one(sc, closed: bool = True, budgets=(DEFAULT,), rate_hz: float = 10.0,
        replan_solver: str = "ipopt") -> dict:  # fmt: skip
    """Plan a scenario and run it in closed loop; the figures of the run (errors as text).

    One closed loop per re-plan time budget in ``budgets`` (None: unlimited, deterministic;
    :data:`DEFAULT`: the rate's, 0.14 s at 10 Hz, 35 ms at 25 Hz); the first is reported as
    ``closed_loop``, the others as ``closed_loop_budget_<b>``. ``rate_hz``: re-plans per
    second; ``replan_solver``: "ipopt", "realtime" or "interior"
    (:class:`toolkit.control.Replanning`).
    """
    row = {"scenario": sc.name, "goal": list(sc.absolute_goal())}
    try:
        model = load_model(sc)
        t0 = time.perf_counter()
        p = plan_push(sc, model)
        row.update(status=p.status, plan_time_s=time.perf_counter() - t0,
                   plan_cpu_s=p.stats.get("total_cpu_s"),
                   iterations=p.stats.get("iterations"), rounds=p.stats.get("rounds"))  # fmt: skip
        if not p.success:
            return row
        chk = audit(p, sc, model)
        row.update(audit=chk["status"], min_clearance_m=chk["min_clearance_m"])
        for i, b in enumerate(budgets if chk["passed"] and closed else ()):
            opts = closed_loop_defaults().at_rate(rate_hz).changed(replan_solver=replan_solver)
            opts = opts if b == DEFAULT else opts.changed(time_budget_s=b)
            _, rep, _ = run_closed_loop(p, sc, model, opts)
            key = "closed_loop" if i == 0 else f"closed_loop_budget_{b}"
            row[key] = {k: rep.get(k) for k in KEYS} | {
                "time_budget_s": opts.deadline.time_budget_s
            }
    except ToolkitError as exc:
        row.update(status="error", error=str(exc))
    return row


def link_obstacle() -> dict:
    """The post under the forearm: MuJoCo open loop of the plans without and with the arm."""
    out = {}
    for flag in (False, True):
        sc = scenario("link_obstacle", link_clearance=flag)
        model = load_model(sc)
        p = plan_push(sc, model)
        row = {"status": p.status, "plan_time_s": p.stats.get("total_time_s")}
        if p.w is not None and "q" in p.kinds:
            row["planned_min_clearance_m"] = audit(p, sc, model)["clearance"]["min_clearance_m"]
            _, rep = run_open_loop(p, sc, model)
            row.update({k: rep[k] for k in ("arm_collisions", "min_link_clearance_m",
                                            "arm_collision_pairs")})  # fmt: skip
        out["with_link_clearance" if flag else "without_link_clearance"] = row
    return out


def formulations(names=("corridor", "link_obstacle")) -> dict:
    """Coal's linearised signed distance against polytope (KKT) separation, per scenario.

    The signed-distance plan as :func:`tasks.arm_pushing.solve.plan` makes it; the polytope
    plan with KKT rows for the same arm-obstacle pairs (:mod:`tasks.arm_pushing.polytope`),
    one solve from the same straight-line guess. Wall and CPU times (build and solve).
    """
    from tasks.arm_pushing.clearance import ClearancePair
    from tasks.arm_pushing.polytope import plan_polytope

    out = {}
    for name in names:
        sc = SCENARIOS[name]
        model = load_model(sc)
        sd = plan_push(sc, model)
        pairs = [ClearancePair(*s.split("|")) for s in sd.stats["clearance_pairs"]]
        pairs = [p for p in pairs if p.other in model.obstacle_names()]
        row = {"pairs": [f"{p.body}|{p.other}" for p in pairs]}
        for label, p in (("signed_distance", sd), ("polytope", plan_polytope(sc, model, pairs))):
            st = p.stats
            row[label] = {"status": p.status, "wall_s": st.get("total_time_s"),
                          "cpu_s": st.get("total_cpu_s"), "iterations": st.get("iterations"),
                          "node_clearance_m": st.get("node_clearance_m")}  # fmt: skip
        print(name, row, flush=True)
        out[name] = row
    return out


def _ok(cl: dict | None, pos: float, head: float) -> bool:
    return bool(cl and cl["final_position_error_m"] <= pos and cl["final_heading_error_rad"]
                <= head and cl["arm_collisions"] == 0)  # fmt: skip


def targets(res: dict) -> dict:
    """The issue's targets, each with the measured value and whether it is met."""
    cor = res["corridor"].get("closed_loop") or {}
    rnd = res["random"]
    within = sum(_ok(r.get("closed_loop"), 0.02, np.radians(5)) for r in rnd)
    times = [r["replan_time_median_s"] for r in [cor] if r]
    lo = res["link_obstacle"] or {"without_link_clearance": {}, "with_link_clearance": {}}
    runs = [r["closed_loop"] for r in [res["corridor"], *rnd] if r.get("closed_loop")]
    misses, replans = (sum(c.get(k, 0) for c in runs) for k in ("deadline_misses", "replans"))
    return {
        "corridor_closed_loop_1cm_3deg": _ok(cor, 0.01, np.radians(3))
        and cor.get("max_joint_limit_violation_rad", 1) == 0
        and cor.get("max_torque_ratio", 2) <= 1,
        "random_within_2cm_5deg": f"{within} / {len(rnd)} (target >= 18 / 20)",
        "random_target_met": within >= 18 and len(rnd) >= 20,
        "nominal_corridor_plan_s": res["corridor"].get("plan_time_s"),
        "nominal_corridor_plan_cpu_s": res["corridor"].get("plan_cpu_s"),
        "nominal_under_5s": (res["corridor"].get("plan_time_s") or 99) < 5.0,
        "replan_median_s": times[0] if times else None,
        "replan_median_under_100ms": bool(times and times[0] <= 0.1),
        "replan_max_under_250ms": bool(cor and cor.get("replan_time_max_s", 1) <= 0.25),
        "corridor_replan_cpu_p95_s": cor.get("replan_cpu_time_p95_s"),
        "deadline_misses_all_runs": f"{misses} / {replans} "
        f"({100 * misses / max(replans, 1):.1f} %, target <= 2 %)",
        "link_obstacle_shown": bool(
            lo["without_link_clearance"].get("arm_collisions", 0) > 0
            and lo["with_link_clearance"].get("arm_collisions", 1) == 0
        ),
    }


def main(argv=None) -> int:
    """Run the benchmark and write benchmark.json; exit 0 when every target is met, else 1."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("out/arm_pushing"))
    ap.add_argument("--no-budget", action="store_true",
                    help="random goals without a re-plan time budget")  # fmt: skip
    ap.add_argument("--random-only", action="store_true",
                    help="only the random goals (no corridor, no link obstacle)")  # fmt: skip
    ap.add_argument("--formulations", action="store_true",
                    help="only: signed distance against polytope rows (minutes)")  # fmt: skip
    ap.add_argument("--replan-rate", type=float, default=10.0, metavar="HZ",
                    help="re-plans per second (budget 35 ms at 25 Hz; default 10)")  # fmt: skip
    ap.add_argument("--replan-solver", choices=REPLAN_SOLVERS, default="ipopt",
                    help="how re-plans are solved (default ipopt, the full MPCC)")  # fmt: skip
    args = ap.parse_args(argv)
    if not args.replan_rate > 0:
        ap.error("--replan-rate must be > 0")
    cl = {"rate_hz": args.replan_rate, "replan_solver": args.replan_solver}
    if args.formulations:
        write_json(args.out / "formulations.json", formulations())
        return 0
    res = {"note": "wall times on a shared, loaded machine (2 cores, several jobs)",
           "random_time_budget_s": None if args.no_budget else
           closed_loop_defaults().at_rate(args.replan_rate).deadline.time_budget_s,
           "replan_rate_hz": args.replan_rate, "replan_solver": args.replan_solver,
           "corridor": {}, "link_obstacle": {}}  # fmt: skip
    if not args.random_only:
        print("corridor ...", flush=True)
        res["corridor"] = one(SCENARIOS["corridor"], budgets=(DEFAULT, None), **cl)
        print(res["corridor"], flush=True)
        print("link obstacle ...", flush=True)
        res["link_obstacle"] = link_obstacle()
    res["random"] = []
    for sc in random_scenarios(args.n, args.seed):
        res["random"].append(one(sc, budgets=(None,) if args.no_budget else (DEFAULT,), **cl))
        print(res["random"][-1], flush=True)
        write_json(args.out / "benchmark.json", res)
    res["targets"] = targets(res)
    write_json(args.out / "benchmark.json", res)
    print(res["targets"])
    t = res["targets"]
    met = all(v for k, v in t.items() if isinstance(v, bool))
    return 0 if met else 1
