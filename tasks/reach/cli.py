"""Command line of the reach: plan around the boxes, audit, replay in MuJoCo, write outputs."""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

from tasks.reach.model import load_model
from tasks.reach.outputs import make_report, write_outputs
from tasks.reach.scenarios import FORMULATIONS, SCENARIOS
from tasks.reach.solve import plan
from tasks.reach.validate import evaluate
from toolkit.cli import (
    ArgParser,
    add_common_flags,
    check_out,
    count,
    files_line,
    print_result,
    run_main,
    seconds,
)
from toolkit.provenance import command_line, versions

DESCRIPTION = (
    "Plan the 3-link arm reach around two boxes, replay it in MuJoCo, write report/plan/HTML/plots."
)


DEFAULT_FORMULATION = "signed_distance"


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    """Arguments: --formulation, --scenario, --out, --no-html, --debug.

    The default folder is out/reach/<scenario> under the working directory, with
    "-<formulation>" appended for a formulation other than the default.
    """
    ap = ArgParser(description=DESCRIPTION)
    ap.add_argument("--formulation", choices=FORMULATIONS, default=DEFAULT_FORMULATION)
    ap.add_argument("--scenario", choices=list(SCENARIOS), default="two_boxes")
    add_common_flags(ap, "out/reach/<scenario>[-<formulation>]")
    args = ap.parse_args(argv)
    if args.out is None:
        name = args.scenario
        if args.formulation != DEFAULT_FORMULATION:
            name += f"-{args.formulation}"
        args.out = Path("out") / "reach" / name
    return args


def _progress(e: dict) -> None:
    res = e.get("residual", 0.0)
    print(f"  Ipopt solve {e['step']} (delta {e['delta']:.1e}): {e['status']} "
          f"({e['iterations']} it, {seconds(e['time_s'])}, residual {res:.1e})",
          flush=True)  # fmt: skip


def plan_and_check(formulation: str, scenario: str = "two_boxes", progress=None) -> dict:
    """Solve, audit and replay; return the pieces (scenario, model, plan, rollout, report)."""
    sc = dataclasses.replace(SCENARIOS[scenario], formulation=formulation)
    model = load_model(sc)
    p = plan(sc, model, progress=progress)
    checks, rollout = evaluate(p, sc, model)
    report = make_report(sc, model, p, checks)
    return {"scenario": sc, "model": model, "plan": p, "rollout": rollout, "report": report}


def _print_summary(r: dict) -> None:
    sim = r.get("sim", {})
    steps = r["homotopy_steps"]
    how = f"{steps} homotopy steps" if steps else "one solve (no complementarity pairs to relax)"
    print(
        f"reach/{r['scenario']} ({r['formulation']}): {r['status']} in "
        f"{seconds(r['solve_time_s'])}, {count(r['iterations'], 'iterations')}, {how}"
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


def verdict(r: dict) -> tuple[int, str]:
    """Exit code and reason: 0 solved with a passed clearance audit, else 1 and why."""
    if r["status"] != "solved":
        return 1, f"not solved ({r['status']})"
    audit = r.get("audit") or {}
    if not audit.get("ok", True):
        pair = " / ".join(audit.get("worst_pair") or [])
        return 1, (
            f"unsafe_between_nodes: {pair} penetrate by "
            f"{-audit['min_distance'] * 1e3:.2f} mm between grid nodes (Coal audit)"
        )
    return 0, "solved, audit passed"


def _run(argv: list[str]) -> int:
    t0 = time.perf_counter()
    args = parse(argv)
    check_out(args.out)  # fail before solving, not after
    print(f"planning reach/{args.scenario} ({args.formulation}) ...", flush=True)
    res = plan_and_check(args.formulation, args.scenario, _progress)
    res["report"]["command"] = command_line(argv, "plan_reach.py")
    res["report"]["versions"] = versions()
    files = write_outputs(args.out, res["scenario"], res["model"], res["plan"], res["report"],
                          res["rollout"], html=not args.no_html)  # fmt: skip
    _print_summary(res["report"])
    print(files_line(args.out, files, t0))
    return print_result(*verdict(res["report"]))


def main(argv: list[str] | None = None) -> int:
    """Run the reach; exit 0 solved and audited, 1 not achieved, 2 bad input.

    Errors end in one line ``error: <what> (<where>)`` on stderr (``--debug``: traceback).
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    return run_main(_run, argv)
