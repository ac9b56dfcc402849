"""Two arms route the belt for a layout, run it in MuJoCo, write plan, report, playback, plots."""

import sys

from tasks.arm_belt.cli import main

if __name__ == "__main__":
    sys.exit(main())
