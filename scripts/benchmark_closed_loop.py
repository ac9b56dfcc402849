"""Benchmark section: closed-loop pushing in MuJoCo per built-in scenario and over random goals.

For every task: the nominal plan, its open-loop MuJoCo replay and the closed-loop (re-planning)
rollout; final position/heading errors, penetration, re-plan times and fallbacks. ``run()``
returns the rows (picked up by scripts/benchmark.py); ``python scripts/benchmark_closed_loop.py``
prints them.
"""

from __future__ import annotations

import json
import time

import numpy as np

from tasks import pushing as ps
from tasks.pushing.summary import HEADING_TOL_DEG as HEAD_TOL_DEG
from tasks.pushing.summary import POSITION_TOL as POS_TOL

SCENARIOS = ("straight", "slipping", "corridor", "min_time", "mode_sequence")
RANDOM_GOALS = 20


def row(task) -> dict:
    """Nominal solve, open-loop and closed-loop replay of one task."""
    scene = ps.load_model(task)
    plan = ps.plan(task, scene)
    out = {
        "task": task.name,
        "goal": list(task.goal),
        "status": plan.status,
        "solve_time_s": plan.stats["solve_time_s"],
    }
    if not plan.success:
        return out
    _, ol = ps.replay(scene, ps.pusher_reference(plan, task, scene.params))
    t0 = time.perf_counter()
    _, cl, _ = ps.run_closed_loop(task, scene, plan)
    out.update(
        open_loop_position_error_m=ol["final_position_error_m"],
        open_loop_heading_error_deg=float(np.degrees(ol["final_heading_error_rad"])),
        closed_loop_position_error_m=cl["final_position_error_m"],
        closed_loop_heading_error_deg=float(np.degrees(cl["final_heading_error_rad"])),
        closed_loop_max_penetration_m=cl["max_penetration_m"],
        replans=cl["replans"],
        replan_time_median_s=cl["replan_time_median_s"],
        replan_time_max_s=cl["replan_time_max_s"],
        fallbacks=cl["fallbacks"],
        control_rate_hz=cl["control_rate_hz"],
        rollout_wall_s=time.perf_counter() - t0,
    )
    out["within_target"] = bool(
        cl["final_position_error_m"] <= POS_TOL
        and out["closed_loop_heading_error_deg"] <= HEAD_TOL_DEG
        and cl["max_penetration_m"] == 0.0
    )
    return out


def _print(r: dict) -> None:
    if "closed_loop_position_error_m" not in r:
        print(f"  {r['task']:24s} nominal plan {r['status']}")
        return
    print(
        f"  {r['task']:24s} open loop {100 * r['open_loop_position_error_m']:6.2f} cm "
        f"{r['open_loop_heading_error_deg']:6.1f}° | closed loop "
        f"{100 * r['closed_loop_position_error_m']:5.2f} cm "
        f"{r['closed_loop_heading_error_deg']:5.2f}° pen {r['closed_loop_max_penetration_m']:.4f}"
        f" | re-plan median {1e3 * r['replan_time_median_s']:.0f} ms max "
        f"{1e3 * r['replan_time_max_s']:.0f} ms, {r['fallbacks']}/{r['replans']} fallbacks"
    )


def run(random_goals: int = RANDOM_GOALS) -> dict:
    """Rows per built-in scenario and per random goal, with the counts within target."""
    scen = []
    for name in SCENARIOS:
        scen.append(row(ps.scenario(name)))
        _print(scen[-1])
    rand = []
    if random_goals:
        for task in ps.random_tasks(random_goals, seed=0):
            rand.append(row(task))
            _print(rand[-1])
    ok = [r for r in rand if r.get("within_target")]
    return {
        "scenarios": scen,
        "random": rand,
        "random_within_target": len(ok),
        "random_count": len(rand),
        "targets": {"position_m": POS_TOL, "heading_deg": HEAD_TOL_DEG},
    }


if __name__ == "__main__":
    result = run()
    print(json.dumps({k: v for k, v in result.items() if k not in ("scenarios", "random")}))
