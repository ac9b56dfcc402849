"""Settings of the pushing closed loop: re-plan grid, budget, sensing, mismatch, warm start."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from tasks.pushing.estimation import ESTIMATORS, FilterTuning
from toolkit.complementarity import Homotopy
from toolkit.control.mpc import LATE_POLICIES, WARM_STARTS
from toolkit.errors import ProblemError
from toolkit.solve import SolveOptions

WARM_START = "previous"
"""The point pusher's warm start of re-plans (``ClosedLoopOptions(warm_start=None)``)."""
HORIZON_INTERVALS = 30
"""The point pusher's grid intervals of the first re-plans (``ClosedLoopOptions(N=None)``)."""
FEWEST_INTERVALS = 10
"""The point pusher's fewest intervals of a re-plan (``ClosedLoopOptions(fewest_intervals=
None)``): its re-plans coarsen as the horizon shrinks."""
MULT_BOUND_PUSH = 1e-3
"""Ipopt's ``warm_start_mult_bound_push`` in re-plans (the toolkit's warm default: 1e-6).

A re-plan starts from a solution whose multipliers of inactive bounds are ~1e-11, far below
the warm barrier parameter: at 1e-6 an unlucky warm solve crawled for 60-170 iterations
(steps cut by the fraction to the boundary). Measured figures: docs/model_and_physics.md,
"Re-plan cost of the pushing closed loop".
"""


def mpc_solve_options(reformulation: str = "penalty") -> SolveOptions:
    """Solve options for re-plans: warm duals, adaptive barrier, homotopy resumed per solve.

    The penalty reformulation is the default: on the built-in scenarios and 20 random goals
    it needed fewer fallbacks than the per-pair relaxation (see scripts/benchmark_closed_loop).

    The warm start lifts every bound multiplier to at least :data:`MULT_BOUND_PUSH` (the
    toolkit's warm default is 1e-6); the primal point stays as it is.
    """
    return SolveOptions(
        reformulation=reformulation,
        warm_start_duals=True,
        ipopt={
            "mu_strategy": "adaptive",
            "max_iter": 200,
            "warm_start_mult_bound_push": MULT_BOUND_PUSH,
        },
        homotopy=Homotopy(),
    )


@dataclass
class ClosedLoopOptions:
    """Settings of the re-planning controller.

    Attributes:
        N: grid intervals of the first re-planned horizons (None: the task's choice, 30 for
            the point pusher, :data:`HORIZON_INTERVALS`).
        fewest_intervals: as a horizon of fixed end shrinks, its re-plans drop to fewer
            intervals (the levels of :func:`interval_levels`, down to this many) whenever
            the interval stays no longer than ``coarsest_interval_s``: the grid keeps that
            resolution instead of refining towards the end, and a re-plan late in the push
            costs less. None: the task's choice (10 for the point pusher,
            :data:`FEWEST_INTERVALS`); equal to ``N``: every re-plan has ``N``.
        coarsest_interval_s: the longest interval a coarsened re-plan may have [s] (the
            obstacles are kept clear at the nodes: with 0.4 s intervals the min-time push
            grazed an obstacle by 0.2 mm between two).
        replan_period: time between re-plans [s] (0.1 s: 10 Hz).
        min_horizon: below this remaining plan time [s] the controller stops re-planning and
            finishes on the last plan.
        time_budget_s: wall-time budget of one re-plan [s] (None: unlimited).
        control_period: period of the pusher commands between re-plans [s].
        press: extra pusher depth along the face normal while pushing [m].
        settle_s: simulated time after the plan's end [s].
        solve_options: options of the re-plan solves.
        goal_weight: weights of the squared final (x, y, θ) errors [1/m², 1/m², 1/rad²] that
            replace the goal constraint in re-plans (a re-plan from a perturbed state must stay
            feasible); None keeps the hard goal.
        pose_noise: standard deviations of the measured slider position (each axis) and
            heading [m, rad].
        latency: age of a measurement when it reaches the controller [s].
        frame_period: time between camera frames [s] (None: one per control tick).
        seed: seed of the measurement noise.
        estimator: "auto" (Kalman filter when there is noise or latency, else the exact
            pose), "ekf" or "none" (the latest measurement as it is).
        filter_tuning: process noise of the filter (None: :class:`FilterTuning`).
        friction_scale: MuJoCo's slider-table and pusher-slider friction over the planner's.
        mass_scale: MuJoCo's slider mass (and inertia) over the planner's.
        late_policy: a re-plan over budget: "next_period" (followed from the tick it would
            have been ready, unless a newer plan is followed by then) or "drop".
        late_window_s: with "next_period", how far past the budget a re-plan may run [s]
            (Ipopt's wall limit grows by it; a solve cut off yields no plan at all).
        clock: wall clock measuring the re-plans against the budget (tests force misses).
        warm_start: how a re-plan is warm started from the last one: "previous" (its
            solution as it is), "shifted" (interpolated to the new time), "nearest" (its
            nodes moved in time whole) or None (the task's choice: "previous" for the point
            pusher, :data:`WARM_START`). The measured figures of each are in
            docs/model_and_physics.md ("Re-plan cost of the pushing closed loop").
    """

    N: int | None = None
    fewest_intervals: int | None = None
    coarsest_interval_s: float = 0.2
    replan_period: float = 0.1
    min_horizon: float = 0.3
    time_budget_s: float | None = 0.14
    control_period: float = 0.01
    press: float = 0.0005
    settle_s: float = 0.3
    solve_options: SolveOptions = field(default_factory=mpc_solve_options)
    goal_weight: tuple[float, float, float] | None = (1e5, 1e5, 1e4)
    pose_noise: tuple[float, float] = (0.0, 0.0)
    latency: float = 0.0
    frame_period: float | None = None
    seed: int | None = 0
    estimator: str = "auto"
    filter_tuning: FilterTuning | None = None
    friction_scale: float = 1.0
    mass_scale: float = 1.0
    late_policy: str = "next_period"
    late_window_s: float = 0.1
    clock: Callable[[], float] | None = None
    warm_start: str | None = None

    def __post_init__(self) -> None:
        if self.estimator not in ESTIMATORS:
            raise ProblemError(f"estimator must be one of {ESTIMATORS}, got {self.estimator!r}")
        if self.late_policy not in LATE_POLICIES:
            raise ProblemError(f"late_policy must be one of {LATE_POLICIES}")
        if self.warm_start is not None and self.warm_start not in WARM_STARTS:
            raise ProblemError(f"warm_start must be one of {WARM_STARTS} or None")
        for name in ("N", "fewest_intervals"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int) and v >= 2):
                raise ProblemError(f"{name} must be an integer >= 2 or None, got {v!r}")
        if self.N and self.fewest_intervals and self.fewest_intervals > self.N:
            raise ProblemError(f"fewest_intervals ({self.fewest_intervals}) exceeds N ({self.N})")
        for name in ("friction_scale", "mass_scale", "coarsest_interval_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ProblemError(f"{name} must be a finite number > 0, got {v}")

    def resolved(self, warm_start: str, N: int, fewest: int) -> ClosedLoopOptions:
        """These options with the task's warm start and intervals where none were chosen."""
        n = self.N or N
        fewest = min(self.fewest_intervals or fewest, n)
        return replace(self, warm_start=self.warm_start or warm_start, N=n, fewest_intervals=fewest)

    def report(self) -> dict:
        """The settings a closed-loop report records (JSON-ready).

        Returns:
            control_rate_hz, horizon_intervals, fewest_intervals, pose_noise [m, rad], latency_s,
            friction_scale, mass_scale, seed, late_policy, time_budget_s, warm_start.
        """
        return {
            "control_rate_hz": 1.0 / self.replan_period,
            "horizon_intervals": self.N,
            "fewest_intervals": self.fewest_intervals,
            "pose_noise": [float(v) for v in self.pose_noise],
            "latency_s": float(self.latency),
            "friction_scale": float(self.friction_scale),
            "mass_scale": float(self.mass_scale),
            "seed": self.seed,
            "late_policy": self.late_policy,
            "time_budget_s": self.time_budget_s,
            "warm_start": self.warm_start,
        }


def interval_levels(N: int, fewest: int) -> list[int]:
    """The interval counts a coarsening re-plan takes, in ascending order.

    Those of ``N / k`` for k = 1, 1.5, 2, 3, 4, ... (N, 2N/3, N/2, N/3, ..., rounded) that are
    at least ``fewest``, and ``fewest`` itself.
    """
    levels = {N, fewest}
    for k in (1.5, 2, 3, 4, 6, 8):
        if round(N / k) >= fewest:
            levels.add(round(N / k))
    return sorted(levels)
