"""Replay a saved pushing plan in MuJoCo and write its playback HTML and report next to it.

Usage: python scripts/playback.py out/pushing/corridor/plan.npz [--out DIR] [--no-sim]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tasks.pushing.outputs import write_playback  # noqa: E402
from tasks.pushing.problem import pusher_reference, scenario  # noqa: E402
from tasks.pushing.replay import replay  # noqa: E402
from tasks.pushing.scene import Obstacle  # noqa: E402
from toolkit.errors import ToolkitError  # noqa: E402
from toolkit.fileio import write_json  # noqa: E402
from toolkit.plan import Plan  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plan", type=Path)
    ap.add_argument("--out", type=Path, help="output folder (default: the plan's folder)")
    ap.add_argument("--no-sim", action="store_true", help="animate the plan only")
    args = ap.parse_args(argv)
    try:
        plan = Plan.load(args.plan)
        meta = plan.meta
        if meta.get("task") != "pusher_slider":
            print(f"error: {args.plan} is not a pusher-slider plan", file=sys.stderr)
            return 2
        task = scenario(
            meta["scenario"],
            goal=tuple(meta["goal"]),
            obstacles=tuple(Obstacle(x, y, h) for x, y, h in meta["obstacles"]),
            faces=tuple(meta["faces"]),
        )
        scene = task.scene()
        ref = pusher_reference(plan, task, scene.params)
        rollout, rep = (None, None) if args.no_sim else replay(scene, ref)
        out = args.out or args.plan.parent
        out.mkdir(parents=True, exist_ok=True)
        html = write_playback(out / "playback.html", scene, ref, rollout)
    except (ToolkitError, KeyError) as exc:
        print(f"error: cannot replay {args.plan}: {exc}", file=sys.stderr)
        return 2
    if rep is not None:
        write_json(out / "replay.json", rep)
        print(f"MuJoCo open loop: final error {rep['final_position_error_m'] * 100:.2f} cm / "
              f"{np.degrees(rep['final_heading_error_rad']):.1f} deg")  # fmt: skip
    print(f"wrote {html}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
