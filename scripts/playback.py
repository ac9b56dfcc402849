"""Replay a saved pushing plan in MuJoCo; write its playback HTML and replay.json next to it.

Usage: python scripts/playback.py out/pushing/corridor/plan.npz [--out DIR] [--no-sim]
"""

import sys

from tasks.pushing.playback_cli import main

if __name__ == "__main__":
    sys.exit(main())
