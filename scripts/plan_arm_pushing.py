"""Plan the panda's push of the slider in joint space, run it in MuJoCo, write the outputs."""

import sys

from tasks.arm_pushing.cli import main

if __name__ == "__main__":
    sys.exit(main())
