"""Solve options (relaxation, homotopy, Ipopt, warm starts) and the Ipopt option set of one NLP."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field, replace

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
_WARM_KEYS = {
    "warm_start_init_point": None,
    "warm_start_bound_push": "bound_push",
    "warm_start_mult_bound_push": "mult_bound_push",
}
"""Ipopt options that belong to :class:`WarmStart`, not to ``SolveOptions.ipopt``."""


@dataclass(frozen=True)
class WarmStart:
    """How the dual warm-start Ipopt instance treats the point and multipliers it is given.

    A warm start comes from a converged solution of a nearby problem (the previous homotopy
    step, the previous re-plan): its primal point is good, and the multipliers of inactive
    bounds are nearly zero. Ipopt moves both off their bounds before it starts; pushing the
    multipliers less far than the barrier parameter leaves steps that the fraction-to-the-
    boundary rule cuts short. The default ``mult_bound_push`` is chosen by measurement over
    the solves that warm-start, homotopy steps and re-plans alike
    (``scripts/benchmark_warm_start.py``).

    Attributes:
        bound_push: Ipopt's ``warm_start_bound_push``: how far the primal point is moved
            inside its bounds (relative) [-].
        mult_bound_push: ``warm_start_mult_bound_push``: the least value a bound multiplier
            starts at [-].
        mu_init: the warm instance's initial barrier parameter ``mu_init`` [-].
    """

    bound_push: float = 1e-6
    mult_bound_push: float = 1e-3
    mu_init: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("bound_push", "mult_bound_push", "mu_init"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise SolverOptionError(f"WarmStart.{name} must be a finite number > 0, got {v!r}")

    def ipopt(self) -> dict:
        """The Ipopt options of the warm instance (``warm_start_init_point`` and these)."""
        return {
            "warm_start_init_point": "yes",
            "warm_start_bound_push": float(self.bound_push),
            "warm_start_mult_bound_push": float(self.mult_bound_push),
            "mu_init": float(self.mu_init),
        }


@dataclass(frozen=True)
class SolveOptions:
    """Options of a solve.

    Attributes:
        reformulation: complementarity relaxation: "per_pair" (2a, α·a·b <= δ for every pair),
            "per_step" (2b, Σ α·a·b <= δ per grid point) or "penalty" (cost += w/δ · Σ a·b).
        homotopy: δ schedule (see :class:`~toolkit.complementarity.Homotopy`); None takes
            :func:`default_homotopy` of the reformulation.
        ipopt: Ipopt options on top of the toolkit's defaults for the problem's class
            (:func:`ipopt_options`), e.g. {"max_iter": 500, "linear_solver": "spral"}; the
            warm-start options are :attr:`warm`'s, not these. Change them with
            :meth:`with_ipopt`.
        expand: expand the MX graph to SX for fast evaluation (recommended).
        warm_start_duals: warm start the multipliers too (a second Ipopt instance with the
            options of :attr:`warm`) when a previous solution is available.
        warm: how that warm instance starts (:class:`WarmStart`).
        progress: callable receiving one dict per homotopy step (delta, status, iterations,
            residual, time_s), e.g. to print progress.
        verbose: print Ipopt's own output.
    """

    reformulation: str = "per_pair"
    homotopy: Homotopy | None = None
    ipopt: dict = field(default_factory=dict)
    expand: bool = True
    warm_start_duals: bool = False
    warm: WarmStart = field(default_factory=WarmStart)
    progress: Callable[[dict], None] | None = None
    verbose: bool = False

    def __post_init__(self):
        reformulation = normalize_reformulation(self.reformulation)
        object.__setattr__(self, "reformulation", reformulation)
        if self.homotopy is None:
            object.__setattr__(self, "homotopy", default_homotopy(reformulation))
        if not isinstance(self.homotopy, Homotopy):
            raise SolverOptionError("homotopy must be a toolkit.Homotopy")
        if not isinstance(self.warm, WarmStart):
            raise SolverOptionError("warm must be a toolkit.options.WarmStart")
        if not isinstance(self.ipopt, dict):
            raise SolverOptionError("ipopt options must be a dict")
        object.__setattr__(self, "ipopt", dict(self.ipopt))
        _check_ipopt(self.ipopt)

    def with_ipopt(self, **options) -> SolveOptions:
        """These options with Ipopt options added or replaced (checked like the originals)."""
        return replace(self, ipopt={**self.ipopt, **options})


def _check_ipopt(ipopt: dict) -> None:
    """Refuse unusable linear solvers, malformed names and warm-start keys (SolverOptionError)."""
    ls = ipopt.get("linear_solver", "mumps")
    if str(ls).lower() in _REFUSED:
        raise SolverOptionError(
            f"Ipopt linear solver '{ls}' {_REFUSED[str(ls).lower()]}; "
            f"use one of {USABLE_LINEAR_SOLVERS}"
        )
    if str(ls).lower() not in USABLE_LINEAR_SOLVERS:
        raise SolverOptionError(
            f"unknown Ipopt linear solver '{ls}'; use one of {USABLE_LINEAR_SOLVERS}"
        )
    for key in ipopt:
        if not isinstance(key, str) or not key.replace("_", "").isalnum():
            raise SolverOptionError(f"malformed Ipopt option name {key!r}")
        if key in _WARM_KEYS:
            name = _WARM_KEYS[key]
            how = f"warm=WarmStart({name}=...)" if name else "warm_start_duals=True"
            raise SolverOptionError(
                f"Ipopt option {key!r} is a warm-start setting: use SolveOptions({how})"
            )


RELAXATION_DELTA0 = 1e-2
"""δ0 of the relaxations (2a, 2b) when no homotopy is given (docs/homotopy.md)."""
RELAXATION_FACTOR = 1e-2
"""δ factor per step of the relaxations: δ = 1e-2, 1e-4, 1e-6, 1e-8 (docs/homotopy.md)."""


def default_homotopy(reformulation: str) -> Homotopy:
    """The δ schedule a reformulation is solved with unless one is given.

    The relaxations start at :data:`RELAXATION_DELTA0` and multiply δ by
    :data:`RELAXATION_FACTOR` per step down to 1e-8; the penalty form starts at δ0 = 1, ×0.1
    (cost weight 1/δ = 1 first). The schedules were chosen by measurement over the tasks'
    MPCCs (``scripts/benchmark_mpcc.py``; docs/homotopy.md).
    """
    if normalize_reformulation(reformulation) == "penalty":
        return Homotopy()
    return Homotopy(delta0=RELAXATION_DELTA0, factor=RELAXATION_FACTOR)


def ipopt_options(options: SolveOptions, has_externals: bool, has_pairs: bool, warm: bool) -> dict:
    """Ipopt options of one NLP: the defaults of its problem class, then ``options.ipopt``.

    The class defaults (chosen by measurement, ``scripts/benchmark_mpcc.py`` and
    ``scripts/benchmark.py``'s floor):

    - without external functions, Ipopt's adaptive barrier update (``mu_strategy``): fewer
      iterations on the smooth swing-ups and the MPCCs alike; with external functions
      (inexact Hessians, e.g. Coal callbacks) Ipopt's own monotone update, which does not
      stall there;
    - with complementarity pairs, ``constr_viol_tol`` 1e-10: the relaxation ``a·b <= δ``
      runs down to δ = 1e-12, and Ipopt's default (1e-4) would call iterates "solved" that
      violate it (the audit's feasibility tolerance is this value).

    Args:
        options: The solve options.
        has_externals: The NLP calls external Functions.
        has_pairs: The NLP has complementarity pairs.
        warm: Options of the dual warm-start instance (:class:`WarmStart` on top).

    Returns:
        The dict for casadi's ``nlpsol(..., {"ipopt": ...})``.
    """
    ip = {
        "print_level": 5 if options.verbose else 0,
        "sb": "yes",
        "linear_solver": "mumps",
    }
    if not has_externals:
        ip["mu_strategy"] = "adaptive"
    if has_pairs:
        ip["constr_viol_tol"] = 1e-10
    ip.update(options.ipopt)
    if warm:
        ip.update(options.warm.ipopt())
    return ip


def one_blas_thread() -> None:
    """Run Ipopt's linear algebra on one thread unless the environment says otherwise.

    casadi's OpenBLAS reads ``OPENBLAS_NUM_THREADS`` when the Ipopt plugin first loads, so
    :class:`toolkit.solve.Solver` calls this before it builds its first Ipopt instance (an
    Ipopt built earlier in the process keeps its threads). On a machine of few cores a
    threaded BLAS competes with the process's other work for them, and the NLPs here are
    small enough that one thread is not slower. Set ``OPENBLAS_NUM_THREADS`` yourself to
    choose otherwise.
    """
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
