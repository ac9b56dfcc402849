"""Plan and validate N random pushes into a resumable dataset folder (serial, processes or Ray).

The runner is ``tasks.pushing.batch_cli`` (``--help`` for the options).

Example:
    python scripts/batch_pushing.py --n 1000 --seed 0 --workers 2 --out out/batch/pushing
    python scripts/batch_pushing.py --n 1000 --backend ray --ray-address HEAD:6379
"""

import sys

from tasks.pushing.batch_cli import main

if __name__ == "__main__":
    sys.exit(main())
