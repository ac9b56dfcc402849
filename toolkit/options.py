"""Solve options (relaxation, homotopy, Ipopt) and the Ipopt option set of one NLP."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field

from toolkit.complementarity import Homotopy, normalize_reformulation
from toolkit.errors import SolverOptionError

USABLE_LINEAR_SOLVERS = ("mumps", "spral")
"""Ipopt linear solvers that work in casadi's wheel."""
_REFUSED = {
    "pardiso": "crashes the process (segmentation fault) in this casadi/Ipopt build",
    "pardisomkl": "is not built into this Ipopt",
    "ma27": "is not available (HSL is not shipped with casadi's wheel)",
    "ma57": "is not available (HSL is not shipped with casadi's wheel)",
    "ma77": "is not available (HSL is not shipped with casadi's wheel)",
    "ma86": "is not available (HSL is not shipped with casadi's wheel)",
    "ma97": "is not available (HSL is not shipped with casadi's wheel)",
    "wsmp": "is not built into this Ipopt",
}


@dataclass
class SolveOptions:
    """Options of a solve.

    Attributes:
        reformulation: complementarity relaxation: "per_pair" (2a, α·a·b <= δ for every pair),
            "per_step" (2b, Σ α·a·b <= δ per grid point) or "penalty" (cost += w/δ · Σ a·b).
        homotopy: δ schedule (see :class:`~toolkit.complementarity.Homotopy`); None takes
            :func:`default_homotopy` of the reformulation.
        ipopt: Ipopt options passed through (e.g. {"max_iter": 500, "linear_solver": "spral"}).
        expand: expand the MX graph to SX for fast evaluation (recommended).
        warm_start_duals: warm start the multipliers too (a second Ipopt instance with
            ``warm_start_init_point``) when a previous solution is available.
        progress: callable receiving one dict per homotopy step (delta, status, iterations,
            residual, time_s), e.g. to print progress.
        verbose: print Ipopt's own output.
    """

    reformulation: str = "per_pair"
    homotopy: Homotopy | None = None
    ipopt: dict = field(default_factory=dict)
    expand: bool = True
    warm_start_duals: bool = False
    progress: Callable[[dict], None] | None = None
    verbose: bool = False

    def __post_init__(self):
        self.reformulation = normalize_reformulation(self.reformulation)
        if self.homotopy is None:
            self.homotopy = default_homotopy(self.reformulation)
        if not isinstance(self.homotopy, Homotopy):
            raise SolverOptionError("homotopy must be a toolkit.Homotopy")
        if not isinstance(self.ipopt, dict):
            raise SolverOptionError("ipopt options must be a dict")
        ls = self.ipopt.get("linear_solver", "mumps")
        if str(ls).lower() in _REFUSED:
            raise SolverOptionError(
                f"Ipopt linear solver '{ls}' {_REFUSED[str(ls).lower()]}; "
                f"use one of {USABLE_LINEAR_SOLVERS}"
            )
        if str(ls).lower() not in USABLE_LINEAR_SOLVERS:
            raise SolverOptionError(
                f"unknown Ipopt linear solver '{ls}'; use one of {USABLE_LINEAR_SOLVERS}"
            )
        for key in self.ipopt:
            if not isinstance(key, str) or not key.replace("_", "").isalnum():
                raise SolverOptionError(f"malformed Ipopt option name {key!r}")


#: δ0 and factor of the relaxations (2a, 2b) when no homotopy is given: δ = 1e-2, 1e-4, 1e-6,
#: 1e-8 (four warm-started solves). Chosen by ``scripts/benchmark_mpcc.py`` on the MPCCs that
#: take the default (2a; cart-pole soft walls lcs and light at N = 100 and 200, pendulum soft
#: walls) against the previous δ0 = 1, ×0.1: 21-73% fewer Ipopt iterations on every one; cost
#: -4.2% (lcs N = 200: 87.90, below the hand-written floor's 88.67), -72% (pendulum: the plan
#: no longer leans on the walls), +2.3% (lcs N = 100), +1.6% and +1.5% (light N = 100, 200).
#: From δ0 = 0.01 the factor 0.01 reaches the same optimum as 0.1 on all five in 25-45% fewer
#: iterations. The tasks that tuned their own schedule (belt drive, reach polytope,
#: estimation) start at 1e-2 as well.
RELAXATION_DELTA0 = 1e-2
RELAXATION_FACTOR = 1e-2


def default_homotopy(reformulation: str) -> Homotopy:
    """The δ schedule a reformulation is solved with unless one is given.

    The relaxations start at :data:`RELAXATION_DELTA0` and multiply δ by
    :data:`RELAXATION_FACTOR` per step down to 1e-8; the penalty form starts at δ0 = 1, ×0.1
    (weight 1/δ = 1; from 0.01 the pushing scenarios take 10-16x longer or fail).
    """
    if normalize_reformulation(reformulation) == "penalty":
        return Homotopy()
    return Homotopy(delta0=RELAXATION_DELTA0, factor=RELAXATION_FACTOR)


def ipopt_options(options: SolveOptions, has_externals: bool, has_pairs: bool, warm: bool) -> dict:
    """Ipopt options of one NLP: the toolkit's defaults, then ``options.ipopt`` on top.

    Args:
        options: The solve options.
        has_externals: The NLP calls external Functions (e.g. Coal callbacks; inexact
            Hessians).
        has_pairs: The NLP has complementarity pairs.
        warm: Options of the dual warm-start instance (``warm_start_init_point``).

    Returns:
        The dict for casadi's ``nlpsol(..., {"ipopt": ...})``.
    """
    ip = {
        "print_level": 5 if options.verbose else 0,
        "sb": "yes",
        "linear_solver": "mumps",
    }
    if not has_externals:
        # re-measured against Ipopt's "monotone" (scripts/benchmark_mpcc.py, ipopt): swing-up
        # N = 100/400/1600 in 72/71/27 iterations instead of 95/93/90, the MPCC tasks in
        # 1.0-3.1x fewer (at the relaxations' default schedule the soft-wall cart-poles and
        # pendulum in 1.7-2.6x fewer; the local optimum moves either way); with external functions
        # (inexact Hessians, e.g. Coal callbacks) it can stall.
        ip["mu_strategy"] = "adaptive"
    if has_pairs:
        # a·b <= δ with δ down to 1e-12 needs a tighter feasibility tolerance than
        # Ipopt's default (1e-4) or "solved" iterates violate the relaxation (and the audit's
        # feasibility tolerance is this value). Re-measured, Ipopt's 1e-4 only moves the
        # local optimum (cost -13% to +1.6%, up to 1.8x the time; at the relaxations' default
        # schedule +0% to +59%, light soft-wall cart-pole N = 100 417.9 vs 262.2): no win, kept.
        ip["constr_viol_tol"] = 1e-10
    ip.update(options.ipopt)
    if warm:
        ip.setdefault("warm_start_init_point", "yes")
        ip.setdefault("warm_start_bound_push", 1e-6)
        ip.setdefault("warm_start_mult_bound_push", 1e-6)
        ip.setdefault("mu_init", 1e-4)
    return ip


def one_blas_thread() -> None:
    """Run Ipopt's linear algebra on one thread unless the environment says otherwise.

    casadi's OpenBLAS reads ``OPENBLAS_NUM_THREADS`` when the Ipopt plugin first loads, so
    :class:`toolkit.solve.Solver` calls this before it builds its first Ipopt instance (an
    Ipopt built earlier in the process keeps its threads). On the 2-core machines the
    threaded BLAS fought for the cores: the belt drive's first 30 routing iterations took
    7.1 s instead of 2.4 s under load; the small pushing re-plans did not change. Set
    ``OPENBLAS_NUM_THREADS`` yourself to choose otherwise.
    """
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
