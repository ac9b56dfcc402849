"""Command line of the reach: plan around the boxes, audit, replay in MuJoCo, write outputs."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

from tasks.reach.model import load_model
from tasks.reach.outputs import make_report, write_outputs
from tasks.reach.scenarios import FORMULATIONS, SCENARIOS
from tasks.reach.solve import plan
from tasks.reach.validate import evaluate
from toolkit.cli import ArgParser, check_out
from toolkit.errors import ToolkitError
from toolkit.provenance import command_line, versions

DESCRIPTION = (
    "Plan the 3-link arm reach around two boxes, replay it in MuJoCo, write report/plan/HTML/plots."
)


DEFAULT_FORMULATION = "signed_distance"


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    """Arguments: --formulation, --scenario, --out, --debug.

    The default folder is out/reach/<scenario> under the working directory, with
    "-<formulation>" appended for a formulation other than the default.
    """
    ap = ArgParser(description=DESCRIPTION)
    ap.add_argument("--formulation", choices=FORMULATIONS, default=DEFAULT_FORMULATION)
    ap.add_argument("--scenario", choices=list(SCENARIOS), default="two_boxes")
    ap.add_argument("--out", type=Path, help="output folder (default out/reach/<variant>)")
    ap.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    args = ap.parse_args(argv)
    if args.out is None:
        name = args.scenario
        if args.formulation != DEFAULT_FORMULATION:
            name += f"-{args.formulation}"
        args.out = Path("out") / "reach" / name
    return args


def _progress(e: dict) -> None:
    res = e.get("residual", 0.0)
    print(f"  homotopy step {e['step']}: delta {e['delta']:.1e} {e['status']} "
          f"({e['iterations']} it, {e['time_s']:.2f} s, residual {res:.1e})")  # fmt: skip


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


def main(argv: list[str] | None = None) -> int:
    """Run the reach; exit 0 solved and audited, 1 not achieved, 2 bad input.

    Errors end in one line ``error: <what> (<where>)`` on stderr (``--debug``: traceback).
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    argv = sys.argv[1:] if argv is None else list(argv)
    t0 = time.perf_counter()
    try:
        args = parse(argv)
        check_out(args.out)  # fail before solving, not after
        res = plan_and_check(args.formulation, args.scenario, _progress)
        res["report"]["command"] = command_line(argv, "plan_reach.py")
        res["report"]["versions"] = versions()
        write_outputs(args.out, res["scenario"], res["model"], res["plan"], res["report"],
                      res["rollout"])  # fmt: skip
    except (ToolkitError, OSError) as exc:
        if "--debug" in argv:
            raise
        msg = str(exc) if isinstance(exc, ToolkitError) else f"{exc.strerror} ({exc.filename})"
        print(f"error: {' '.join(msg.split())}", file=sys.stderr)
        return 2
    r = res["report"]
    _print_summary(r)
    print(
        f"  wrote {args.out}/{{plan.npz, report.json, playback.html, plots.png}} "
        f"({time.perf_counter() - t0:.1f} s total)"
    )
    code, reason = verdict(r)
    print(f"result: {'achieved' if code == 0 else 'not achieved'} ({reason})")
    return code
