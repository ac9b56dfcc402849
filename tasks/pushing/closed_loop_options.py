"""Settings of the pushing closed loop, one part per concern, and the point pusher's defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass

from tasks.pushing.estimation import Sensing
from toolkit.complementarity import Homotopy
from toolkit.control.replanning import Deadline, Replanning
from toolkit.errors import ProblemError
from toolkit.options import SolveOptions
from toolkit.settings import changed, field_names, part


@dataclass(frozen=True)
class ReplanGrid:
    """When the closed loop re-plans, over which grid, and how the goal enters the re-plans.

    Attributes:
        N: grid intervals of the first re-planned horizons.
        fewest_intervals: as a horizon of fixed end shrinks, its re-plans drop to fewer
            intervals (the levels of :func:`interval_levels`, down to this many) whenever
            the interval stays no longer than ``coarsest_interval_s``: the grid keeps that
            resolution instead of refining towards the end, and a late re-plan costs less.
            Equal to ``N``: every re-plan has ``N``.
        coarsest_interval_s: the longest interval a coarsened re-plan may have [s] (obstacles
            are kept clear at the nodes only).
        replan_period: time between re-plans [s] (0.1 s: 10 Hz).
        min_horizon: below this remaining plan time [s] the controller stops re-planning and
            finishes on the last plan.
        goal_weight: weights of the squared final (x, y, θ) errors [1/m², 1/m², 1/rad²] that
            replace the goal constraint in re-plans (a re-plan from a perturbed state must stay
            feasible); None keeps the hard goal.
    """

    N: int = 30
    fewest_intervals: int = 10
    coarsest_interval_s: float = 0.2
    replan_period: float = 0.1
    min_horizon: float = 0.3
    goal_weight: tuple[float, float, float] | None = (1e5, 1e5, 1e4)

    def __post_init__(self) -> None:
        for name in ("N", "fewest_intervals"):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 2):
                raise ProblemError(f"{name} must be an integer >= 2, got {v!r}")
        if self.fewest_intervals > self.N:
            raise ProblemError(f"fewest_intervals ({self.fewest_intervals}) exceeds N ({self.N})")
        for name in ("coarsest_interval_s", "replan_period", "min_horizon"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ProblemError(f"{name} must be a finite number > 0, got {v}")
        w = self.goal_weight
        if w is not None and (len(w) != 3 or not all(math.isfinite(v) and v >= 0 for v in w)):
            raise ProblemError(f"goal_weight must be three finite weights >= 0 or None, got {w}")

    def levels(self) -> list[int]:
        """The interval counts a coarsening re-plan takes (:func:`interval_levels`)."""
        return interval_levels(self.N, self.fewest_intervals)


@dataclass(frozen=True)
class Execution:
    """How the pusher is commanded between re-plans, and how long the rollout runs.

    Attributes:
        control_period: period of the pusher commands [s].
        press: extra pusher depth along the face normal while pushing [m].
        settle_s: simulated time after the plan's end [s].
    """

    control_period: float = 0.01
    press: float = 0.0005
    settle_s: float = 0.3

    def __post_init__(self) -> None:
        if not (math.isfinite(self.control_period) and self.control_period > 0):
            raise ProblemError(f"control_period must be > 0 [s], got {self.control_period}")
        for name in ("press", "settle_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ProblemError(f"{name} must be a finite number >= 0, got {v}")


REPLAN_IPOPT_CAP = {"max_iter": 200}
"""Ipopt's iteration cap of every re-plan (the only change from the toolkit's class defaults
that the arm's re-plans keep)."""

REPLAN_IPOPT = {**REPLAN_IPOPT_CAP, "mumps_permuting_scaling": 0, "mumps_scaling": 0}
"""Ipopt options of the re-plans, chosen on recorded re-plan problems (docs/realtime_replan.md,
"Second session"): MUMPS without its scaling pass, the same iteration counts and costs on
recorded re-plans at ~10 % less CPU on these small KKT systems (closed loops drift apart in
the last digits, as any change of rounding makes them). Stopping at tol 1e-6 / feasibility
1e-8 saved another ~10 % per re-plan but made the noisy corridor at 25 Hz fail 7 re-plans and
end 2.4 cm off: not kept."""


def mpc_solve_options(reformulation: str = "penalty", ipopt: dict | None = None) -> SolveOptions:
    """Solve options of the re-plans: warm duals, the penalty form resumed per solve.

    The penalty reformulation is the default: on the built-in scenarios and random goals it
    needed fewer fallbacks than the per-pair relaxation (``scripts/benchmark_closed_loop.py``).
    Ipopt runs with ``ipopt`` (None: :data:`REPLAN_IPOPT`).
    """
    return SolveOptions(
        reformulation=reformulation,
        warm_start_duals=True,
        ipopt=dict(REPLAN_IPOPT if ipopt is None else ipopt),
        homotopy=Homotopy(),
    )


DEFAULT_RATE_HZ = 10.0
"""The re-plan rate the point pusher's budget (0.14 s) was chosen for [Hz]."""
BUDGET_SHARE = 0.875
"""At other rates, the share of the period a re-plan may take (35 ms at 25 Hz) [-]."""
FAST_RATE_N = 20
"""Above :data:`DEFAULT_RATE_HZ`, the most intervals of a re-plan: at 25 Hz, 20 intervals kept
the accuracy of 30 (the corridor and 19 of 20 random goals under noise, latency and friction
x0.8, untimed) at a third less re-plan CPU, and 15 did not (the corridor 3.2 cm off);
docs/realtime_replan.md."""


def _replanning() -> Replanning:
    """The point pusher's re-plan solves: warm from the previous solution, a 0.14 s budget."""
    deadline = Deadline(time_budget_s=0.14, late_policy="next_period", late_window_s=0.1)
    return Replanning(mpc_solve_options(), warm_start="previous", deadline=deadline)


@dataclass(frozen=True)
class ClosedLoopOptions:
    """Settings of the re-planning controller, one part per concern.

    The defaults are the point pusher's (:func:`closed_loop_defaults`); a task that builds
    on it states its own (``tasks.arm_pushing.closed_loop_defaults()``). Change fields with
    :meth:`changed`. What MuJoCo's slider is like (friction, mass) is not a controller
    setting: see :class:`tasks.pushing.sim.Mismatch`.

    Attributes:
        grid: when and over which grid the controller re-plans (:class:`ReplanGrid`).
        replanning: how each re-plan is solved: solve options, warm start and the deadline
            (:class:`toolkit.control.Replanning`).
        sensing: how the controller sees the slider (:class:`tasks.pushing.estimation.
            Sensing`).
        execution: the pusher commands between re-plans (:class:`Execution`).
    """

    grid: ReplanGrid = part(ReplanGrid)
    replanning: Replanning = part(_replanning)
    sensing: Sensing = part(Sensing)
    execution: Execution = part(Execution)

    def __post_init__(self) -> None:
        kinds = {"grid": ReplanGrid, "replanning": Replanning, "sensing": Sensing,
                 "execution": Execution}  # fmt: skip
        for name, kind in kinds.items():
            if not isinstance(getattr(self, name), kind):
                raise ProblemError(f"ClosedLoopOptions.{name} must be a {kind.__name__}")

    def changed(self, **changes) -> ClosedLoopOptions:
        """A copy with fields of any part replaced by name (e.g. ``time_budget_s=None``).

        Raises:
            ProblemError: a name no part has (the message lists them), or a bad value.
        """
        return changed(self, **changes)

    @property
    def deadline(self) -> Deadline:
        """The re-plans' deadline (``replanning.deadline``)."""
        return self.replanning.deadline

    def report(self) -> dict:
        """The settings a closed-loop report records (JSON-ready).

        Returns:
            control_rate_hz, horizon_intervals, fewest_intervals, pose_noise [m, rad], latency_s,
            seed, late_policy, time_budget_s, warm_start, replan_rate_hz (re-plans per second,
            the same figure as control_rate_hz) and replan_solver ("ipopt", "realtime" or
            "interior").
        """
        g = self.grid
        return {
            "control_rate_hz": 1.0 / g.replan_period,
            "horizon_intervals": g.N,
            "fewest_intervals": g.fewest_intervals,
            **self.sensing.report(),
            **self.deadline.report(),
            "warm_start": self.replanning.warm_start,
            "replan_rate_hz": 1.0 / g.replan_period,
            "replan_solver": self.replanning.replan_solver,
        }

    def at_rate(self, hz: float) -> ClosedLoopOptions:
        """These options re-planning ``hz`` times a second, with the budget of that rate.

        The period is 1/hz; at :data:`DEFAULT_RATE_HZ` the budget and late window stay as they
        are (today's 10 Hz settings), at any other rate the budget is :data:`BUDGET_SHARE` of
        the period (35 ms at 25 Hz) and late results stay of use for one more period. Above
        :data:`DEFAULT_RATE_HZ` the re-plans have at most :data:`FAST_RATE_N` intervals
        (fewer intervals where they already had fewer; change ``N`` afterwards to choose),
        and a re-plan stopped by its budget warms the next one (``warm_from_unfinished``:
        at 25 Hz its iterations carry on in the next period instead of starting again from
        the last solution; fewer deadline misses in docs/realtime_replan.md).

        Raises:
            ProblemError: a rate that is not a finite number > 0.
        """
        if not (isinstance(hz, int | float) and math.isfinite(hz) and hz > 0):
            raise ProblemError(f"the re-plan rate must be a finite number > 0 [Hz], got {hz!r}")
        opts = self.changed(replan_period=1.0 / hz)
        if hz > DEFAULT_RATE_HZ:
            opts = opts.changed(warm_from_unfinished=True)
            if opts.grid.N > FAST_RATE_N:
                fewest = min(opts.grid.fewest_intervals, FAST_RATE_N)
                opts = opts.changed(N=FAST_RATE_N, fewest_intervals=fewest)
        if hz == DEFAULT_RATE_HZ or self.deadline.time_budget_s is None:
            return opts
        return opts.changed(time_budget_s=BUDGET_SHARE / hz, late_window_s=1.0 / hz)


def closed_loop_defaults() -> ClosedLoopOptions:
    """The point pusher's closed loop: 30 intervals coarsening to 10, 10 Hz, a 0.14 s budget."""
    return ClosedLoopOptions()


def closed_loop_fields() -> list[str]:
    """The field names :meth:`ClosedLoopOptions.changed` takes."""
    return field_names(ClosedLoopOptions())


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
