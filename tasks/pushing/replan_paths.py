"""Today's Ipopt re-plan and the real-time paths side by side on recorded pushing re-plans.

Used by ``scripts/benchmark_closed_loop.py --side-by-side``: closed loops record their re-plan
problems (:func:`tasks.pushing.run_closed_loop` with ``record=True``), and
:func:`toolkit.control.compare.replay_recorded` solves each with every path.
"""

from __future__ import annotations

from pathlib import Path

from tasks.pushing.closed_loop import run_closed_loop
from tasks.pushing.closed_loop_options import (
    REPLAN_IPOPT_CAP,
    closed_loop_defaults,
    mpc_solve_options,
)
from tasks.pushing.model import load_model
from tasks.pushing.scenarios import random_tasks, scenario
from tasks.pushing.sim import Mismatch
from tasks.pushing.solve import plan as plan_task
from toolkit.control.compare import replay_recorded, side_by_side
from toolkit.fileio import write_json
from toolkit.provenance import markdown_table

WORLD = ("friction_scale", "mass_scale")
"""The condition fields that describe the simulated world (:class:`Mismatch`)."""

SIDE_BY_SIDE_FILE = Path("out/benchmark_closed_loop_side_by_side.json")


def ipopt_variants() -> dict:
    """Other Ipopt settings replayed beside the re-plans' own: the toolkit's class defaults.

    ``ipopt_class_defaults`` is the re-plan solve without :data:`tasks.pushing.
    closed_loop_options.REPLAN_IPOPT` (only its iteration cap), so the side-by-side shows
    what those settings change.
    """
    return {"ipopt_class_defaults": mpc_solve_options(ipopt=REPLAN_IPOPT_CAP)}


def run_side_by_side(random_goals: int, rate_hz: float, every: int, conditions: dict,
                     seed: int = 0, out: Path = SIDE_BY_SIDE_FILE) -> dict:  # fmt: skip
    """Today's Ipopt re-plan and the real-time path on the same recorded re-plan problems.

    The corridor and ``random_goals`` random goals run in closed loop at ``rate_hz`` under
    each condition, untimed (deterministic), with the Ipopt path; every ``every``-th re-plan
    problem (warm start, measured state, constants) is solved again by each path of
    :data:`toolkit.control.compare.PATHS` and of :func:`ipopt_variants`, CPU time by
    ``time.process_time``.

    Args:
        random_goals: random goals besides the corridor (``random_tasks(n, seed=0)``).
        rate_hz: re-plans per second.
        every: replay every k-th recorded re-plan.
        conditions: name -> fields of ``Sensing`` and ``Mismatch`` (as the benchmark's).
        seed: seed of the measurement noise.
        out: JSON file of the rows and the summary.

    Returns:
        rows, summary (:func:`toolkit.control.compare.side_by_side`), table and settings.
    """
    tasks = [scenario("corridor"), *random_tasks(random_goals, seed=0)]
    rows = []
    for task in tasks:
        scene = load_model(task)
        plan = plan_task(task, scene)
        if not plan.success:
            continue
        for name, cond in conditions.items():
            world = Mismatch(**{k: v for k, v in cond.items() if k in WORLD})
            sensing = {k: v for k, v in cond.items() if k not in WORLD}
            opts = closed_loop_defaults().changed(seed=seed, **sensing).at_rate(rate_hz)
            opts = opts.changed(time_budget_s=None)
            _, _, ctrl = run_closed_loop(task, scene, plan, opts, world=world, record=True)
            ctrl.rh.recorded = ctrl.rh.recorded[::every]
            for r in replay_recorded(ctrl.rh, variants=ipopt_variants()):
                rows.append({"task": task.name, "condition": name, **r})
            a = rows[-1]
            print(f"  {task.name:14s} {name:28s} {len(ctrl.rh.recorded)} problems; last: ipopt "
                  f"{1e3 * a['ipopt']['cpu_time_s']:.1f} ms, realtime "
                  f"{1e3 * a['realtime']['cpu_time_s']:.1f} ms ({a['realtime']['solver']}), "
                  f"interior {1e3 * a['interior']['cpu_time_s']:.1f} ms "
                  f"({a['interior']['solver']})", flush=True)  # fmt: skip
    result = {"replan_rate_hz": rate_hz, "every": every, "seed": seed,
              "conditions": list(conditions), "tasks": len(tasks), "rows": rows,
              "summary": side_by_side(rows),
              "machine_note": "CPU time (time.process_time) of this process; the machine was "
              "shared, so wall times are not reported"}  # fmt: skip
    result["table"] = _side_table(result["summary"])
    write_json(out, result)
    return result


def _side_table(summary: list[dict]) -> str:
    head = ("path", "problems", "solved", "by the fast path", "CPU p50 / p95 / max ms",
            "iterations (median)", "abs(cost - Ipopt's) median / max", "max violation",
            "max complementarity")  # fmt: skip
    rows = [(a["path"], a["problems"], a["solved"], a["by_realtime"],
             f"{1e3 * a['cpu_p50_s']:.1f} / {1e3 * a['cpu_p95_s']:.1f} / "
             f"{1e3 * a['cpu_max_s']:.0f}", f"{a['iterations_median']:.0f}",
             f"{a['cost_diff_median']:.1e} / {a['cost_diff_max']:.1e}",
             f"{a['max_violation']:.1e}", f"{a['max_complementarity']:.1e}")
            for a in summary]  # fmt: skip
    return markdown_table(head, rows)


def side_by_side_sections(res: dict) -> list[tuple[str, str]]:
    """The page of ``--side-by-side``: one row per re-plan path."""
    text = (f"{res['summary'][0]['problems']} recorded re-plan problems (every {res['every']}"
            f"th re-plan of the corridor and {res['tasks'] - 1} random goals at "
            f"{res['replan_rate_hz']:g} Hz, untimed, under {', '.join(res['conditions'])}), "
            "each solved from the same warm start by today's path (the full MPCC through "
            "Ipopt with the re-plans' settings), the real-time path (contact mode held, FATROP on "
            "the stage-wise NLP, Ipopt's MPCC as fallback), the held-mode solve alone, the "
            "interior-point path (the same NLP as Ipopt's, the toolkit's interior-point "
            "iterations, six per casadi call, Ipopt's MPCC as fallback), its iterations alone and "
            "Ipopt with the toolkit's class defaults instead of the re-plans' settings "
            "(`ipopt_class_defaults`: MUMPS's scaling pass on). CPU "
            "time is this process's (`time.process_time`) on a shared machine. Cost: the "
            "objective without the pair penalty; violation: dynamics defects, bounds and "
            "path constraints.\n\n"
            + res["table"])  # fmt: skip
    return [("Re-plan paths side by side", text)]


__all__ = ["ipopt_variants", "run_side_by_side", "side_by_side_sections"]
