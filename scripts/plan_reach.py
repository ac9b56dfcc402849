"""Plan the 3-link arm reach around two boxes, replay it in MuJoCo, write report/plan/HTML/plots."""

import sys

from tasks.reach.cli import main

if __name__ == "__main__":
    sys.exit(main())
