"""Warm-start benchmark: the default WarmStart.mult_bound_push over the tasks that warm-start.

Every solve that warm-starts the multipliers (a homotopy step after the first, a re-plan from
the previous one) runs Ipopt's warm instance with ``toolkit.options.WarmStart``. This script
solves each such task with each candidate ``mult_bound_push`` as the default (one subprocess
per value, so no cached solver carries over): the reach (both formulations), the belt layouts,
the cart-pole parameter estimation (model and MuJoCo data) and the pusher's closed loop on the
corridor under noise, latency and friction x0.8 without a wall budget (deterministic). It
reports iterations, outcomes and CPU time, and writes docs/benchmarks/warm_start.md.
Usage: python scripts/benchmark_warm_start.py [--values 1e-6 1e-3] [--estimation-seeds 4]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from unittest import mock

from toolkit.fileio import write_json
from toolkit.options import WarmStart
from toolkit.provenance import machine, markdown_table, write_page

PAGE = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "warm_start.md"


def _plan_row(plan, cpu_s: float) -> dict:
    return {
        "status": plan.status,
        "iterations": int(plan.stats.get("iterations", 0)),
        "objective": float(plan.stats.get("objective", float("nan"))),
        "cpu_s": cpu_s,
    }


def _cpu(fn):
    c0 = time.process_time()
    out = fn()
    return out, time.process_time() - c0


def measure(seeds: int) -> dict:
    """Every warm-starting task solved with the current WarmStart default: rows by name."""
    import tasks
    from tasks.belt_drive.scenarios import layout
    from tasks.cartpole import estimation as ce
    from tasks.pushing import Mismatch, closed_loop_defaults, run_closed_loop

    rows: dict[str, dict] = {}
    reach = tasks.get("reach")
    for sc in reach.SCENARIOS.values():
        for form in ("signed_distance", "polytope"):
            s = dataclasses.replace(sc, formulation=form)
            p, c = _cpu(lambda s=s: reach.plan(s, reach.load_model(s)))
            rows[f"reach {sc.name} {form}"] = _plan_row(p, c)
    belt = tasks.get("belt_drive")
    layouts = [sc for k, sc in belt.SCENARIOS.items() if k != "too_far"]
    layouts += [layout(0.2, 0.0, 0.04, 0.03), layout(0.17, 0.06, 0.05, 0.025)]
    for sc in layouts:
        p, c = _cpu(lambda sc=sc: belt.plan(sc, belt.load_model(sc)))
        rows[f"belt {sc.name}"] = _plan_row(p, c)
    for seed in range(seeds):
        for source in ("model", "mujoco"):
            r, c = _cpu(
                lambda s=seed, src=source: ce.run(ce.RunSpec(seed=s, sigma=0.01, source=src))
            )
            err = max(r["rel_error"].values())
            rows[f"estimation {source} seed {seed}"] = {
                "status": r["status"], "iterations": r["iterations"], "cpu_s": c,
                "max_rel_error": err,
            }  # fmt: skip
    pushing = tasks.get("pushing")
    sc = pushing.SCENARIOS["corridor"]
    model = pushing.load_model(sc)
    plan = pushing.plan(sc, model)
    opts = closed_loop_defaults().changed(
        pose_noise=(0.002, 0.0175), latency=0.1, seed=0, time_budget_s=None
    )
    (_, rep, _), c = _cpu(
        lambda: run_closed_loop(sc, model, plan, opts, world=Mismatch(friction_scale=0.8))
    )
    rows["pushing closed loop corridor (noisy, no budget)"] = {
        "status": f"{100 * rep['final_position_error_m']:.2f} cm",
        "iterations": rep["replan_iterations_total"], "cpu_s": c,
        "fallbacks": rep["fallbacks"], "failed_solves": rep["failed_solves"],
    }  # fmt: skip
    return rows


def run_value(value: float, seeds: int) -> dict:
    """:func:`measure` with ``WarmStart.mult_bound_push`` defaulting to ``value``."""
    defaults = (WarmStart.bound_push, value, WarmStart.mu_init)
    with mock.patch.object(WarmStart.__init__, "__defaults__", defaults):
        assert WarmStart().mult_bound_push == value
        return measure(seeds)


def page_sections(result: dict) -> list[tuple[str, str]]:
    """One row per task, one column group per candidate value."""
    values = result["values"]
    names = list(result["rows"][str(values[0])])
    head = ["solve"]
    for v in values:
        head += [f"{v:g}: outcome", f"{v:g}: iterations", f"{v:g}: CPU [s]"]
    rows, totals = [], {v: 0 for v in values}
    for n in names:
        row = [n]
        for v in values:
            r = result["rows"][str(v)][n]
            extra = f", max rel. error {r['max_rel_error']:.3f}" if "max_rel_error" in r else ""
            extra += f", {r['fallbacks']} fallbacks" if "fallbacks" in r else ""
            row += [f"{r['status']}{extra}", r["iterations"], f"{r['cpu_s']:.2f}"]
            totals[v] += r["iterations"]
        rows.append(tuple(row))
    total = ", ".join(f"{v:g}: {totals[v]} iterations" for v in values)
    text = (
        "Each column group solves every task with that `mult_bound_push` as the toolkit's "
        "default (`toolkit.options.WarmStart`). CPU time is the process's (the machine may "
        f"be shared: compare iterations first). Totals: {total}.\n\n"
        + markdown_table(tuple(head), rows)
    )
    return [("Tasks that warm-start", text)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--values", type=float, nargs="+", default=[1e-6, 1e-3],
                    help="candidate warm_start_mult_bound_push values [-]")  # fmt: skip
    ap.add_argument("--estimation-seeds", type=int, default=4, help="estimation runs per source")
    ap.add_argument("--out", default="out/benchmark_warm_start.json", help="result file")
    ap.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    ap.add_argument("--one", type=float, help=argparse.SUPPRESS)  # internal: one value
    args = ap.parse_args(argv)
    if args.one is not None:
        print(json.dumps(run_value(args.one, args.estimation_seeds)))
        return 0
    started = machine()
    result = {"values": args.values, "rows": {}}
    for v in args.values:
        print(f"mult_bound_push {v:g} ...", flush=True)
        cmd = [sys.executable, __file__, "--one", repr(v),
               "--estimation-seeds", str(args.estimation_seeds)]  # fmt: skip
        with tempfile.TemporaryFile("w+") as log:
            run = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=log, text=True)
            if run.returncode != 0:
                log.seek(0)
                print(log.read()[-2000:], file=sys.stderr)
                return 1
        result["rows"][str(v)] = json.loads(run.stdout.strip().splitlines()[-1])
    write_json(args.out, result)
    for heading, body in page_sections(result):
        print(f"\n## {heading}\n\n{body}")
    if not args.no_page:
        title = "Warm starts: the default multiplier push over the tasks that warm-start"
        write_page(args.page, title,
                   argv, page_sections(result), program="python scripts/benchmark_warm_start.py",
                   started=started)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
