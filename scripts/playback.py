"""Replay a saved pushing plan in MuJoCo; write replay.html and replay.json next to it.

Usage: python scripts/playback.py out/pushing/corridor/plan.npz [--out DIR] [--no-sim] [--force]
The run's own playback.html (with the closed loop) is never replaced (see
tasks/pushing/playback_cli.py).
"""

import sys

from tasks.pushing.playback_cli import main

if __name__ == "__main__":
    sys.exit(main())
