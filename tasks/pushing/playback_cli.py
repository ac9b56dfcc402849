"""Replay a saved pushing plan in MuJoCo; write its playback HTML and replay report next to it.

Usage: python scripts/playback.py out/pushing/corridor/plan.npz [--out DIR] [--no-sim]
Writes DIR/playback.html and, unless --no-sim, DIR/replay.json (the open-loop replay's report;
the plan's own report.json is left alone). DIR is the plan's folder unless --out is given.
Exit codes: 0 written; 2 bad input (one `error: ...` line on stderr; --debug: traceback).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from tasks.pushing.geometry import squares
from tasks.pushing.model import load_model
from tasks.pushing.outputs import write_playback
from tasks.pushing.reference import pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.request import ArgParser, RequestError, check_out
from tasks.pushing.scenarios import scenario
from toolkit.errors import ToolkitError
from toolkit.fileio import write_json
from toolkit.plan import Plan


def parse(argv=None) -> argparse.Namespace:
    """Parse the command line of playback (errors: :class:`RequestError`)."""
    ap = ArgParser(description=__doc__.splitlines()[0])
    ap.add_argument("plan", type=Path)
    ap.add_argument("--out", type=Path, help="output folder (default: the plan's folder)")
    ap.add_argument("--no-sim", action="store_true", help="animate the plan only")
    ap.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    return ap.parse_args(argv)


def load_task(path: Path):
    """The plan in ``path`` and the scenario it was made for (from the plan's metadata)."""
    plan = Plan.load(path)
    meta = plan.meta
    if meta.get("task") != "pusher_slider":
        raise RequestError(
            f"{path} is not a pusher-slider plan (task {meta.get('task')!r})", "PLAN"
        )
    if plan.status.split(":")[0] in ("infeasible", "error", "max_iterations"):
        raise RequestError(
            f"{path} holds a failed solve (status {plan.status!r}); nothing to replay", "PLAN"
        )
    try:
        task = scenario(
            meta["scenario"],
            goal=tuple(meta["goal"]),
            obstacles=squares(meta["obstacles"]),
            faces=tuple(meta["faces"]),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise RequestError(f"{path}: its metadata lacks the scenario ({exc!r})", "PLAN") from exc
    return plan, task


def run(args: argparse.Namespace) -> int:
    """Load, replay, write; return the exit code."""
    plan, task = load_task(args.plan)
    out = args.out or args.plan.parent
    check_out(out)
    scene = load_model(task)
    ref = pusher_reference(plan, task, scene.params)
    if plan.status != "solved":
        print(f"note: the plan's status is {plan.status!r}; replaying it anyway", flush=True)
    rollout, rep = (None, None) if args.no_sim else replay(scene, ref)
    if (out / "playback.html").exists():
        print(f"note: replacing {out / 'playback.html'} (now without the closed loop)", flush=True)
    html = write_playback(out / "playback.html", scene, ref, rollout, goal=task.goal)
    if rep is not None:
        write_json(out / "replay.json", rep)
        print(
            f"MuJoCo open loop: final error {rep['final_position_error_m'] * 100:.2f} cm / "
            f"{np.degrees(rep['final_heading_error_rad']):.1f} deg"
        )
        print(f"wrote {html} and {out / 'replay.json'}")
    else:
        print(f"wrote {html}")
    return 0


def main(argv=None) -> int:
    """Run playback; return 0 on success, 2 for a bad or foreign plan file."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        return run(parse(argv))
    except (ToolkitError, OSError) as exc:
        if "--debug" in argv:
            raise
        msg = str(exc) if isinstance(exc, ToolkitError) else f"{exc.strerror} ({exc.filename})"
        print(f"error: cannot replay: {msg}", file=sys.stderr)
        return 2
