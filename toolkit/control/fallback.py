"""A fast re-plan path tried first, the toolkit's Ipopt MPCC as its fallback.

The real-time paths (:mod:`toolkit.control.realtime`, :mod:`toolkit.control.interior`) share
this shape: a cheaper solve of the same re-plan problem whose point the toolkit's audit judges
(:meth:`toolkit.solve.Solver.point_plan`); when it is not "solved", the same re-plan goes to
the full MPCC through the homotopy (:class:`toolkit.solve.Solver`) with the wall time left.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod

from toolkit.options import SolveOptions
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.solve import Solver


class FallbackSolver(ABC):
    """A re-plan Solver whose :meth:`attempt` runs first and Ipopt's MPCC after it fails.

    Same interface as :class:`toolkit.solve.Solver` (``solve``, ``tr``, ``problem``,
    ``signature``, ``instance_options``). Its plans record ``replan_solver`` (:attr:`path`
    or, after a fallback, "ipopt"); a fallback's plan also records the attempt's verdict
    (``realtime_status``), iterations (``realtime_iterations``) and wall time
    (``realtime_time_s``), and its ``solve_time_s`` includes the attempt.

    Args:
        problem: the problem statement.
        options: solve options of the full MPCC (the fallback).
        fallback: solve the full MPCC when the attempt fails; without it the failed attempt
            is returned (and not followed).
        retry_after: after a failed attempt, the next this many re-plans go to the full MPCC
            at once (0: always attempt first).
    """

    path = "fast"
    """The name this path records as ``replan_solver``."""

    def __init__(self, problem: Problem, options: SolveOptions, fallback: bool = True,
                 retry_after: int = 0):  # fmt: skip
        self.full = Solver(problem, options)
        self.tr, self.problem = self.full.tr, problem
        self.signature = self.full.signature
        self.fallback, self.retry_after = bool(fallback), int(retry_after)
        self.skip = 0
        """Re-plans left that go to the full MPCC at once (after a failed attempt)."""

    @property
    def instance_options(self) -> dict:
        """The Ipopt options of the fallback's instances."""
        return self.full.instance_options

    def solve(self, guess=None, initial=None, constants=None, signals=None, delta_start=None,
              time_budget_s=None, duals=None) -> Plan:  # fmt: skip
        """Attempt the fast path; fall back to the full MPCC (arguments of Solver.solve)."""
        t0 = time.perf_counter()
        args = {"guess": guess, "initial": initial, "constants": constants, "signals": signals,
                "delta_start": delta_start}  # fmt: skip
        if self.skip > 0 and self.fallback:
            self.skip -= 1
            plan = self.full.solve(**args, time_budget_s=time_budget_s, duals=duals)
            plan.stats.update(replan_solver="ipopt", realtime_status="skipped")
            return plan
        plan = self.attempt(**args, duals=duals)
        if plan.success or not self.fallback:
            return plan
        self.skip = self.retry_after
        spent = time.perf_counter() - t0
        budget = None if time_budget_s is None else max(time_budget_s - spent, 1e-6)
        full = self.full.solve(**args, time_budget_s=budget, duals=duals)
        full.stats.update(replan_solver="ipopt", realtime_status=plan.status,
                          realtime_iterations=plan.stats["iterations"],
                          realtime_time_s=plan.stats["solve_time_s"])  # fmt: skip
        full.stats["solve_time_s"] = full.stats["solve_time_s"] + spent
        return full

    @abstractmethod
    def prepare(self, initial: dict | None = None) -> None:
        """Build what the fast path needs for the bounds ``initial`` gives (outside timing)."""

    @abstractmethod
    def attempt(self, guess=None, initial=None, constants=None, signals=None,
                delta_start=None, duals=None) -> Plan:  # fmt: skip
        """The fast path alone (no fallback): its audited Plan, solved or not."""


__all__ = ["FallbackSolver"]
