"""Replay a saved pushing plan in MuJoCo; write its playback HTML and replay report next to it.

Usage: python scripts/playback.py out/pushing/corridor/plan.npz [--out DIR] [--no-sim]
Writes DIR/replay.html (the plan and its open-loop MuJoCo replay) and, unless --no-sim,
DIR/replay.json (the replay's report). DIR is the plan's folder unless --out is given. The
run's own playback.html (with the closed loop) and report.json are never touched; an earlier
replay.html / replay.json is replaced only with --force.
Exit codes: 0 written; 2 bad input (one `error: ...` line on stderr; --debug: traceback).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from tasks.pushing.geometry import squares
from tasks.pushing.model import load_model
from tasks.pushing.outputs import write_playback
from tasks.pushing.reference import pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.request import ArgParser, RequestError, check_out
from tasks.pushing.scenarios import scenario
from toolkit.cli import add_common_flags, files_line, print_result, run_main
from toolkit.fileio import write_json
from toolkit.plan import Plan


def parse(argv=None) -> argparse.Namespace:
    """Parse the command line of playback (errors: :class:`RequestError`)."""
    ap = ArgParser(description=__doc__.splitlines()[0])
    ap.add_argument("plan", type=Path)
    ap.add_argument("--no-sim", action="store_true", help="animate the plan only")
    ap.add_argument("--force", action="store_true", help="replace an earlier replay.html/json")
    add_common_flags(ap, "the plan's folder", html=False)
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


HTML, REPORT = "replay.html", "replay.json"
"""The files playback writes (never the run's playback.html or report.json)."""


def _check_free(out: Path, names: list[str], force: bool) -> None:
    """Refuse to replace an earlier replay without --force (RequestError naming it)."""
    taken = [n for n in names if (out / n).exists()]
    if taken and not force:
        raise RequestError(f"{out / taken[0]} exists; --force replaces it", "--force")


def run(args: argparse.Namespace) -> int:
    """Load, replay, write; return the exit code."""
    plan, task = load_task(args.plan)
    out = args.out or args.plan.parent
    names = [HTML] if args.no_sim else [HTML, REPORT]
    check_out(out)
    _check_free(out, names, args.force)
    scene = load_model(task)
    ref = pusher_reference(plan, task, scene.params)
    if plan.status != "solved":
        print(f"note: the plan's status is {plan.status!r}; replaying it anyway", flush=True)
    rollout, rep = (None, None) if args.no_sim else replay(scene, ref)
    write_playback(out / HTML, scene, ref, rollout, goal=task.goal)
    if rep is not None:
        write_json(out / REPORT, rep)
        print(
            f"MuJoCo open loop: final error {rep['final_position_error_m'] * 100:.2f} cm / "
            f"{np.degrees(rep['final_heading_error_rad']):.1f} deg"
        )
    print(files_line(out, names))
    return print_result(0, "replayed" if rep is not None else "plan animated (no MuJoCo run)")


def main(argv=None) -> int:
    """Run playback; return 0 on success, 2 for a bad or foreign plan file."""
    return run_main(lambda a: run(parse(a)), argv, what="cannot replay: ")
