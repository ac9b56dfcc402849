"""Benchmark the panda's pushes (corridor, seeded random goals, link obstacle) in MuJoCo."""

import sys

from tasks.arm_pushing.benchmark import main

if __name__ == "__main__":
    sys.exit(main())
