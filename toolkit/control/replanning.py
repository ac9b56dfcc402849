"""Settings of receding-horizon re-planning: the deadline, the warm start, why a plan was kept."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

from toolkit.control.interior import Interior
from toolkit.control.realtime import REPLAN_SOLVERS, RealTime
from toolkit.errors import ProblemError
from toolkit.options import SolveOptions
from toolkit.settings import part

STEP_SHARE = 0.7
"""Share of a re-plan's time budget one homotopy step (one Ipopt call) may use."""
LATE_POLICIES = ("drop", "next_period")
"""What :class:`~toolkit.control.mpc.RecedingHorizon` does with a solve that misses its deadline."""
WARM_STARTS = ("shifted", "previous", "nearest")
"""How :class:`~toolkit.control.mpc.RecedingHorizon` warm starts a re-plan from the last iterate."""


class ReplanReason(str, Enum):
    """Why a re-plan's result was not followed at its deadline ("" when it was)."""

    FOLLOWED = ""
    OVER_BUDGET = "over budget"
    """It solved, but after its wall-time budget."""
    TIME_LIMIT = "time limit"
    """Its wall-time limit stopped it before it solved."""
    FAILED = "solve failed"
    """It ended without a solution (infeasible, iteration limit, ...)."""

    @property
    def missed_deadline(self) -> bool:
        """Whether the result was not there in time (over budget or stopped by the limit)."""
        return self in (ReplanReason.OVER_BUDGET, ReplanReason.TIME_LIMIT)


@dataclass(frozen=True)
class Deadline:
    """A wall-time budget per re-plan, and what becomes of a result that misses it.

    A re-plan at time t is due at t: its budget is the computation allowed before that
    deadline, so the command at t never waits for a solve.

    Attributes:
        time_budget_s: wall-time budget of one re-plan [s] (None: unlimited, deterministic).
            :data:`STEP_SHARE` of it bounds each homotopy step (Ipopt's ``max_wall_time``),
            and no step starts that would end past it if it took as long as the step before:
            a warm re-plan whose pairs are not yet complementary needs a second step.
        late_policy: a result over budget is "drop"ped, or followed from the first control
            tick after it would have been ready ("next_period").
        late_window_s: with "next_period", how far past the budget a result is still of use
            [s]: each step's Ipopt wall limit grows by it, so a slow solve ends late instead
            of being cut off.
        clock: wall clock [s] measuring each solve (None: ``time.perf_counter``; tests pass
            :class:`~toolkit.control.mpc.SolveTimeClock` to force misses).
    """

    time_budget_s: float | None = None
    late_policy: str = "drop"
    late_window_s: float = 0.0
    clock: Callable[[], float] | None = None

    def __post_init__(self) -> None:
        b = self.time_budget_s
        if b is not None and not (isinstance(b, int | float) and math.isfinite(b) and b > 0):
            raise ProblemError(f"time_budget_s must be a positive number or None, got {b!r}")
        if self.late_policy not in LATE_POLICIES:
            raise ProblemError(
                f"late_policy must be one of {LATE_POLICIES}, got {self.late_policy!r}"
            )
        w = self.late_window_s
        if not (isinstance(w, int | float) and math.isfinite(w) and w >= 0):
            raise ProblemError(f"late_window_s must be a finite number >= 0, got {w!r}")

    @property
    def step_budget_s(self) -> float | None:
        """The share of the budget one homotopy step may use [s] (None: unlimited)."""
        return None if self.time_budget_s is None else STEP_SHARE * float(self.time_budget_s)

    @property
    def ipopt_wall_limit_s(self) -> float | None:
        """Ipopt's ``max_wall_time`` per homotopy step [s] (None: unlimited).

        The step budget, plus the late window when late results are followed.
        """
        if self.time_budget_s is None:
            return None
        window = self.late_window_s if self.late_policy == "next_period" else 0.0
        return self.step_budget_s + float(window)

    def report(self) -> dict:
        """``time_budget_s`` and ``late_policy`` (JSON-ready)."""
        return {"late_policy": self.late_policy, "time_budget_s": self.time_budget_s}


@dataclass(frozen=True)
class Replanning:
    """How every re-plan of a :class:`~toolkit.control.mpc.RecedingHorizon` is solved.

    Attributes:
        solve_options: options of every Solver built (homotopy, Ipopt, warm-start settings).
        warm_start: how a re-plan starts from the last iterate: "shifted" (interpolated onto
            the new grid at the new time, multipliers as they were), "previous" (the solution
            of the solve just before, of the same structure, as it is, with the measured
            initial state; after a failed solve, or for another structure, shifted) or
            "nearest" (moved in time like "shifted", each new node taking the values of the
            old node nearest in time, so that its pairs stay complementary). On a shrinking
            horizon of fixed end, whose nodes keep their share of the remaining time,
            "previous" keeps pairs complementary and multipliers consistent where
            interpolation breaks both; a fast system re-planned rarely may need the
            interpolation. Measured choices: docs/model_and_physics.md ("Re-plan cost").
        warm_from_unfinished: warm start the next re-plan from the last iterate even when it
            did not converge (time or iteration limit); otherwise from the last success.
        deadline: the wall-time budget and the late policy.
        replan_solver: "ipopt" (every re-plan the full MPCC through the homotopy, as
            :class:`~toolkit.solve.Solver` solves it), "realtime" (the contact mode of the
            warm start held, FATROP on the stage-wise NLP, the full MPCC as fallback:
            :mod:`toolkit.control.realtime`) or "interior" (the same NLP as Ipopt's by the
            toolkit's interior-point iterations in casadi calls, the full MPCC as fallback:
            :mod:`toolkit.control.interior`).
        realtime: settings of the real-time path (:class:`~toolkit.control.realtime.RealTime`).
        interior: settings of the interior-point path
            (:class:`~toolkit.control.interior.Interior`).
    """

    solve_options: SolveOptions = field(default_factory=SolveOptions)
    warm_start: str = "shifted"
    warm_from_unfinished: bool = False
    deadline: Deadline = part(Deadline)
    replan_solver: str = "ipopt"
    realtime: RealTime = part(RealTime)
    interior: Interior = part(Interior)

    def __post_init__(self) -> None:
        if self.warm_start not in WARM_STARTS:
            raise ProblemError(f"warm_start must be one of {WARM_STARTS}, got {self.warm_start!r}")
        if not isinstance(self.solve_options, SolveOptions):
            raise ProblemError("Replanning.solve_options must be a toolkit SolveOptions")
        if not isinstance(self.deadline, Deadline):
            raise ProblemError("Replanning.deadline must be a toolkit.control.Deadline")
        if self.replan_solver not in REPLAN_SOLVERS:
            raise ProblemError(
                f"replan_solver must be one of {REPLAN_SOLVERS}, got {self.replan_solver!r}"
            )
        if not isinstance(self.realtime, RealTime):
            raise ProblemError("Replanning.realtime must be a toolkit.control.RealTime")
        if not isinstance(self.interior, Interior):
            raise ProblemError("Replanning.interior must be a toolkit.control.Interior")

    def solver_options(self) -> SolveOptions:
        """The options a re-plan Solver is built with.

        The solve options with Ipopt's wall limit per step added, unless they set
        ``max_wall_time`` themselves.
        """
        wall = self.deadline.ipopt_wall_limit_s
        if wall is None or "max_wall_time" in self.solve_options.ipopt:
            return self.solve_options
        return self.solve_options.with_ipopt(max_wall_time=wall)
