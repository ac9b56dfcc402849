"""Monte Carlo of soft-wall cart-pole parameter estimation (mc, mp, k) against noise level.

Writes out/estimation/results.json and out/estimation/estimation_boxplots.png (or under --out
DIR), lists them and ends in a ``result: ...`` line; the runner is
``tasks.cartpole.estimation_cli`` (``--help`` for the options).

Example:
    python scripts/estimate_params.py --runs 20 --seed 0
"""

import sys

from tasks.cartpole.estimation_cli import main

if __name__ == "__main__":
    sys.exit(main())
