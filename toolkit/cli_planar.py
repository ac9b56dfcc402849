"""Flags and console lines of planar re-planning runners: goal, obstacles, horizon, re-plans.

The pushing runners share them (plan_pushing and plan_arm_pushing): the same flag means the
same thing in both. Nothing here knows what is pushed: the words come from the runner.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from toolkit.cli import RequestError, seconds
from toolkit.control.replanning import REPLAN_SOLVERS

REPLAN_RATE_HZ = 10.0
"""Default re-plan rate of the closed loop [Hz] (``ReplanGrid.replan_period`` = 0.1 s)."""


def add_push_flags(ap: argparse.ArgumentParser, start: str, thing: str = "object") -> None:
    """Add the goal, obstacle, horizon and re-plan flags (--replan-rate, --replan-solver).

    The flags mean the same in every pushing runner: --obstacle replaces the scenario's
    obstacles, --add-obstacle adds to them.

    Args:
        ap: The runner's parser.
        start: Where goal and obstacles are measured from (words for --help).
        thing: What is pushed (words for --help).
    """
    ap.add_argument("--goal", nargs=3, type=float, metavar=("X", "Y", "THETA"),
                    help=f"goal {thing} pose relative to {start}: X, Y [m], heading THETA "
                    "[rad]")  # fmt: skip
    ap.add_argument(
        "--obstacle",
        nargs=3,
        type=float,
        action="append",
        metavar=("X", "Y", "HALF_SIZE"),
        help="square obstacle at X, Y [m] with half side HALF_SIZE [m]; REPLACES the "
        "scenario's obstacles (repeatable)",
    )
    ap.add_argument(
        "--add-obstacle",
        nargs=3,
        type=float,
        action="append",
        metavar=("X", "Y", "HALF_SIZE"),
        help="square obstacle X, Y, HALF_SIZE [m] added to the scenario's (repeatable)",
    )
    ap.add_argument("--no-obstacles", action="store_true", help="remove the scenario's obstacles")
    ap.add_argument("--duration", type=float, metavar="SECONDS",
                    help="push duration (horizon) [s] of a single-phase, fixed-duration "
                    "scenario")  # fmt: skip
    ap.add_argument("--N", type=int, help="grid intervals per phase (>= 2)")
    ap.add_argument("--replan-rate", type=float, default=REPLAN_RATE_HZ, metavar="HZ",
                    help=f"closed-loop re-plan rate [Hz] (default {REPLAN_RATE_HZ:g})")  # fmt: skip
    ap.add_argument("--replan-solver", choices=REPLAN_SOLVERS, default=REPLAN_SOLVERS[0],
                    help="how each re-plan is solved: ipopt (the full MPCC, default), realtime "
                    "(the contact mode held, FATROP; the full MPCC when the mode must change; "
                    "experimental) or interior (the toolkit's interior-point iterations on the "
                    "same NLP, the full MPCC when they fail; experimental)")  # fmt: skip


def replan_options(options: Any, rate_hz: float, solver: str = REPLAN_SOLVERS[0]) -> Any:
    """``options`` re-planning at ``rate_hz`` [Hz] (``replan_period`` = 1 / rate) with ``solver``.

    ``options`` is a closed loop's settings with ``grid.replan_period``,
    ``execution.control_period`` [s] and ``changed(**fields)`` (as the pushing tasks'); when
    it has ``at_rate(hz)`` (which also fits the time budget to the period) that is used.

    Raises:
        RequestError: Naming --replan-rate for a rate that is not a finite number > 0 or
            above the command rate.
    """
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise RequestError(f"{rate_hz:g} Hz; give a rate > 0", "--replan-rate")
    fastest = 1.0 / options.execution.control_period
    if rate_hz > fastest:
        raise RequestError(f"{rate_hz:g} Hz is above the command rate of {fastest:g} Hz",
                           "--replan-rate")  # fmt: skip
    if solver != options.replanning.replan_solver:
        options = options.changed(replan_solver=solver)
    if rate_hz == 1.0 / options.grid.replan_period:
        return options
    if hasattr(options, "at_rate"):
        return options.at_rate(rate_hz)
    return options.changed(replan_period=1.0 / rate_hz)


def duration_hint(distance: float, speed: float, duration: float | None,
                  factor: float = 1.5) -> str:  # fmt: skip
    """A hint "; try --duration S" for a push too short for its distance, or "".

    S is ``factor`` times the shortest duration that covers the straight ``distance`` [m] at
    the speed bound ``speed`` [m/s] (turns and detours need more), rounded up to whole
    seconds; "" when ``duration`` [s] is None (free) or already that long.
    """
    if duration is None:
        return ""
    need = math.ceil(factor * distance / speed)
    if need <= duration:
        return ""
    return f"; try --duration {need} (a longer horizon)"


def reach_limit(distance: float, speed: float, duration: float, mover: str = "tool") -> str | None:
    """Why ``distance`` [m] is out of reach at ``speed`` [m/s] within ``duration`` [s], or None.

    ``mover`` names what moves at ``speed`` (words for the message).
    """
    most = speed * duration
    if distance <= most:
        return None
    return (
        f"the goal is {distance:.2f} m from the start but the {mover} covers at most "
        f"{speed:g} m/s x {duration:g} s = {most:.2f} m"
    )


def longer_horizon(distance: float, speed: float, duration: float | None,
                   factor: float = 1.5) -> str:  # fmt: skip
    """The reach limit of a push and a --duration that would cover it, or "".

    The pushed object moves no faster than the tool pushing it, so a push of duration T
    covers at most speed x T; see :func:`duration_hint` for the duration proposed.
    """
    hint = duration_hint(distance, speed, duration, factor)
    if not hint:
        return ""
    return (
        f"; the goal is {distance:.2f} m from the start and the tool covers at most "
        f"{speed:g} m/s x {duration:g} s = {speed * duration:.2f} m{hint}"
    )


def closed_loop_line(cl: dict) -> str:
    """The re-plans in words, naming fallbacks, failed re-plans and deadline misses if any."""
    n = cl["replans"]
    text = (
        f"re-plans: {n} at {cl['control_rate_hz']:g} Hz, median "
        f"{seconds(cl['replan_time_median_s'])}, max {seconds(cl['replan_time_max_s'])}"
    )
    if cl.get("replan_cpu_time_median_s") is not None and cl.get("replan_cpu_time_p95_s"):
        text += (
            f" (CPU median {seconds(cl['replan_cpu_time_median_s'])}, "
            f"p95 {seconds(cl['replan_cpu_time_p95_s'])})"
        )
    if cl.get("replan_solver", "ipopt") != "ipopt":
        text += f"; {cl.get('realtime_solved', 0)} of {n} by the {cl['replan_solver']} path"
    bad = [
        (cl.get("fallbacks", 0), "fallbacks (kept the last plan)"),
        (cl.get("failed_solves", 0), "failed re-plans"),
        (cl.get("deadline_misses", 0), "deadline misses"),
    ]
    said = [f"{k} {what}" for k, what in bad if k]
    if said:
        text += f"; WARNING: {', '.join(said)} of {n} re-plans"
    return text
