"""Tracking a plan in MuJoCo: the plan's own TVLQR feedback, run by the simulator."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

from toolkit.control.feedback import LinearFeedback
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.sim.tracking import Tracking, track
from toolkit.solve import Solver


def track_plan(
    mj: mujoco.MjModel,
    problem: Problem,
    plan: Plan,
    Q: Sequence[float],
    R: Sequence[float],
    watch: Sequence[str] = (),
    control_dt: float = 1e-3,
) -> tuple[Tracking, LinearFeedback]:
    """Track a plan of ``problem`` in MuJoCo with its planned controls plus TVLQR.

    Args:
        mj: the model (``(qpos, qvel)`` = the stacked state, ``ctrl`` = the stacked controls).
        problem: the problem the plan solves (its step is linearised for the gains).
        plan: the nominal plan.
        Q: state weights of the TVLQR (one per state entry).
        R: control weights (one per control entry).
        watch: geom names whose contact normal force is recorded.
        control_dt: control period [s].

    Returns:
        The tracking run and the feedback that produced it.
    """
    fb = LinearFeedback(Solver(problem), plan, Q, R)
    return track(mj, fb, plan.duration, control_dt=control_dt, watch=watch), fb
