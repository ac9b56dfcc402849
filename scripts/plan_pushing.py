"""Plan a push around obstacles, run it in MuJoCo, write plan, report, playback and plots.

Usage: python scripts/plan_pushing.py [--scenario corridor] [--goal X Y THETA] ...
(see tasks/pushing/cli.py for the options and outputs).
"""

import sys

from tasks.pushing.cli import main

if __name__ == "__main__":
    sys.exit(main())
