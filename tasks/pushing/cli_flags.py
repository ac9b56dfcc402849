"""Flags and console lines both pushing runners share (plan_pushing and plan_arm_pushing)."""

from __future__ import annotations

import argparse
import math

import numpy as np

from tasks.pushing.closed_loop_options import ClosedLoopOptions
from tasks.pushing.scenarios import Scenario
from toolkit.cli import RequestError, seconds

REPLAN_RATE_HZ = 10.0
"""Default re-plan rate of the closed loop [Hz] (``ReplanGrid.replan_period`` = 0.1 s)."""


def add_push_flags(ap: argparse.ArgumentParser, start: str) -> None:
    """Add --goal, --obstacle, --add-obstacle, --no-obstacles, --duration, --N, --replan-rate.

    The flags mean the same in every pushing runner: --obstacle replaces the scenario's
    obstacles, --add-obstacle adds to them.

    Args:
        ap: The runner's parser.
        start: Where goal and obstacles are measured from (words for --help).
    """
    ap.add_argument("--goal", nargs=3, type=float, metavar=("X", "Y", "THETA"),
                    help=f"goal slider pose relative to {start}: X, Y [m], heading THETA "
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


def replan_options(options: ClosedLoopOptions, rate_hz: float) -> ClosedLoopOptions:
    """``options`` re-planning at ``rate_hz`` [Hz] (``replan_period`` = 1 / rate).

    Raises:
        RequestError: Naming --replan-rate for a rate that is not a finite number > 0.
    """
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise RequestError(f"{rate_hz:g} Hz; give a rate > 0", "--replan-rate")
    fastest = 1.0 / options.execution.control_period
    if rate_hz > fastest:
        raise RequestError(f"{rate_hz:g} Hz is above the command rate of {fastest:g} Hz",
                           "--replan-rate")  # fmt: skip
    if rate_hz == 1.0 / options.grid.replan_period:
        return options
    return options.changed(replan_period=1.0 / rate_hz)


def duration_hint(task: Scenario, factor: float = 1.5) -> str:
    """A hint "; try --duration S" for a push too short for its distance at v_max, or "".

    S is ``factor`` times the shortest duration that covers the straight distance at the
    pusher's speed bound (turns and detours need more), rounded up to whole seconds.
    Free-duration scenarios and mode sequences get no hint (their duration is free).
    """
    if task.duration is None or len(task.faces) > 1:
        return ""
    dist = float(np.hypot(task.goal[0] - task.start[0], task.goal[1] - task.start[1]))
    need = math.ceil(factor * dist / task.v_max)
    if need <= task.duration:
        return ""
    return f"; try --duration {need} (a longer horizon)"


def longer_horizon(task: Scenario, factor: float = 1.5) -> str:
    """The reach limit of a push and a --duration that would cover it, or "".

    The slider moves no faster than the pusher (v_max), so a push of duration T covers at
    most v_max x T; see :func:`duration_hint` for the duration proposed.
    """
    hint = duration_hint(task, factor)
    if not hint:
        return ""
    dist = float(np.hypot(task.goal[0] - task.start[0], task.goal[1] - task.start[1]))
    return (
        f"; the goal is {dist:.2f} m from the start and the tool covers at most "
        f"{task.v_max:g} m/s x {task.duration:g} s = {task.v_max * task.duration:.2f} m"
        f"{hint}"
    )


def closed_loop_line(cl: dict) -> str:
    """The re-plans in words, naming fallbacks, failed re-plans and deadline misses if any."""
    n = cl["replans"]
    text = (
        f"re-plans: {n} at {cl['control_rate_hz']:g} Hz, median "
        f"{seconds(cl['replan_time_median_s'])}, max {seconds(cl['replan_time_max_s'])}"
    )
    bad = [
        (cl.get("fallbacks", 0), "fallbacks (kept the last plan)"),
        (cl.get("failed_solves", 0), "failed re-plans"),
        (cl.get("deadline_misses", 0), "deadline misses"),
    ]
    said = [f"{k} {what}" for k, what in bad if k]
    if said:
        text += f"; WARNING: {', '.join(said)} of {n} re-plans"
    return text
