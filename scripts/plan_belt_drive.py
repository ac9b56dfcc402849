"""Plan the belt routing for a layout, replay it in MuJoCo, write plan, report, playback, plots."""

import sys

from tasks.belt_drive.cli import main

if __name__ == "__main__":
    sys.exit(main())
