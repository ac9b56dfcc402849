"""Replay a saved pushing plan in MuJoCo and write its playback HTML and report next to it.

Usage: python scripts/playback.py out/pushing/corridor/plan.npz [--out DIR] [--no-sim]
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
from tasks.pushing.scenarios import scenario
from toolkit.errors import ToolkitError
from toolkit.fileio import write_json
from toolkit.plan import Plan


def parse(argv=None) -> argparse.Namespace:
    """Parse the command line of playback."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plan", type=Path)
    ap.add_argument("--out", type=Path, help="output folder (default: the plan's folder)")
    ap.add_argument("--no-sim", action="store_true", help="animate the plan only")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    """Run playback; return 0 on success, 2 for a bad or foreign plan file."""
    args = parse(argv)
    try:
        plan = Plan.load(args.plan)
        meta = plan.meta
        if meta.get("task") != "pusher_slider":
            print(f"error: {args.plan} is not a pusher-slider plan", file=sys.stderr)
            return 2
        task = scenario(
            meta["scenario"],
            goal=tuple(meta["goal"]),
            obstacles=squares(meta["obstacles"]),
            faces=tuple(meta["faces"]),
        )
        scene = load_model(task)
        ref = pusher_reference(plan, task, scene.params)
        rollout, rep = (None, None) if args.no_sim else replay(scene, ref)
        out = args.out or args.plan.parent
        out.mkdir(parents=True, exist_ok=True)
        html = write_playback(out / "playback.html", scene, ref, rollout)
    except (ToolkitError, KeyError, TypeError, ValueError) as exc:
        print(f"error: cannot replay {args.plan}: {exc}", file=sys.stderr)
        return 2
    if rep is not None:
        write_json(out / "replay.json", rep)
        print(f"MuJoCo open loop: final error {rep['final_position_error_m'] * 100:.2f} cm / "
              f"{np.degrees(rep['final_heading_error_rad']):.1f} deg")  # fmt: skip
    print(f"wrote {html}")
    return 0
