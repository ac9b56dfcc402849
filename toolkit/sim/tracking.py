"""A plan tracked in MuJoCo by a feedback controller, and contact forces compared with the plan.

Generic (any model whose ``(qpos, qvel)`` is the problem's stacked state and whose ``ctrl``
is its stacked controls). The simulator only rolls out: the feedback is made by
:mod:`toolkit.control` (:func:`toolkit.control.tracking.track_plan` builds one and runs it here).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import mujoco
import numpy as np

from toolkit.errors import SimulationError
from toolkit.plan import Plan
from toolkit.sim.contacts import normal_force
from toolkit.sim.rollout import run, steps_per


class Tracker(Protocol):
    """What :func:`track` needs of a feedback: the nominal trajectory and its control law.

    :class:`toolkit.control.LinearFeedback` is one.
    """

    t_nodes: np.ndarray
    """(K,) node times of the nominal plan [s]."""
    x_nom: np.ndarray
    """(K, nx) nominal stacked states at the nodes."""

    def control(self, t: float, x: np.ndarray) -> dict[str, np.ndarray]:
        """Controls by block name at time t [s] from the measured stacked state x."""


@dataclass
class Tracking:
    """A MuJoCo run that tracked a plan, sampled at every control update.

    Attributes:
        t: (K,) times [s].
        x: (K, nx) MuJoCo state ``(qpos, qvel)``.
        x_ref: (K, nx) the plan's state at those times (linear between nodes).
        u: (K, nu) applied controls (held until the next sample).
        force: geom name -> (K,) total MuJoCo contact normal force on that geom [N].
    """

    t: np.ndarray
    x: np.ndarray
    x_ref: np.ndarray
    u: np.ndarray
    force: dict[str, np.ndarray] = field(default_factory=dict)

    def error(self, cols: slice | list[int]) -> float:
        """Largest |x − x_ref| over time and the given state columns."""
        return float(np.max(np.abs(self.x[:, cols] - self.x_ref[:, cols])))


def track(
    mj: mujoco.MjModel,
    feedback: Tracker,
    duration: float,
    control_dt: float = 1e-3,
    watch: Sequence[str] = (),
) -> Tracking:
    """Run ``feedback`` (its nominal plan + TVLQR) in MuJoCo from the plan's first state.

    The model's ``(qpos, qvel)`` must be the problem's stacked state and its ``ctrl`` the
    stacked controls. The control is recomputed every ``control_dt`` [s] (a multiple of the
    model's time step) and held in between; the last sample is at ``duration`` [s]. The
    stepping is :func:`toolkit.sim.rollout.run`.

    Raises:
        SimulationError: a control step that is not a multiple of the time step, or divergence.
    """
    sub = steps_per(control_dt, mj.opt.timestep)
    if sub < 1 or abs(sub * mj.opt.timestep - control_dt) > 1e-9 * control_dt:
        raise SimulationError(f"control_dt {control_dt} s is no multiple of {mj.opt.timestep} s")
    data = mujoco.MjData(mj)
    x0 = feedback.x_nom[0]
    data.qpos[:], data.qvel[:] = x0[: mj.nq], x0[mj.nq :]
    mujoco.mj_forward(mj, data)
    geoms = [mj.geom(name).id for name in watch]

    def state() -> np.ndarray:
        return np.concatenate([data.qpos, data.qvel])

    def control() -> np.ndarray:
        return np.concatenate(list(feedback.control(data.time, state()).values()))

    def apply(u: np.ndarray, _elapsed: float) -> None:
        data.ctrl[:] = u

    def record(u: np.ndarray | None, _elapsed: float) -> tuple:
        return data.time, state(), u, [normal_force(mj, data, g) for g in geoms]

    rows = run(mj, data, duration, control, apply, record, control_dt, control_dt)
    t, x, u, force = (np.array(c, dtype=float) for c in zip(*rows, strict=True))
    x_ref = np.column_stack([np.interp(t, feedback.t_nodes, c) for c in feedback.x_nom.T])
    force = force.reshape(len(t), len(geoms))
    return Tracking(t, x, x_ref, u, {name: force[:, j] for j, name in enumerate(watch)})


def report(tr: Tracking, fb: Tracker, plan: Plan, controller: str) -> dict:
    """The fields every tracking validation reports (JSON-ready).

    Returns:
        ``validated_in``, ``plan_status``, ``controller``, ``final_state`` and
        ``final_state_error`` (max |x_mujoco(T) − x_plan(T)| over the state entries).
    """
    return {
        "validated_in": "mujoco",
        "plan_status": plan.status,
        "controller": controller,
        "final_state": tr.x[-1].tolist(),
        "final_state_error": float(np.max(np.abs(tr.x[-1] - fb.x_nom[-1]))),
    }


def contact_agreement(
    tr: Tracking, plan: Plan, lam: np.ndarray, names: Sequence[str], force_tol: float = 1e-2
) -> dict:
    """Compare planned contact forces ``lam`` (N, n) with MuJoCo's on geoms ``names``.

    Forces are compared at the interval ends. A geom counts as touched where its force
    exceeds ``max(force_tol, 1 % of the largest planned force)`` [N]. The contact agrees when
    plan and MuJoCo touch in the same (interval, geom) entries 90 % of the time and either
    both touch somewhere or neither does.
    """
    t_end = plan.t_intervals()
    mj = np.column_stack([np.interp(t_end, tr.t, tr.force[n]) for n in names])
    thr = max(force_tol, 0.01 * float(lam.max()))
    planned, seen = lam > thr, mj > thr
    agreement = float(np.mean(planned == seen))
    return {
        "contact_agrees": bool(agreement >= 0.9 and planned.any() == seen.any()),
        "planned_contact_intervals": int(planned.any(axis=1).sum()),
        "mujoco_contact_intervals": int(seen.any(axis=1).sum()),
        "contact_agreement": agreement,
        "max_planned_force": float(lam.max()),
        "max_mujoco_force": float(mj.max()),
        "max_force_error": float(np.max(np.abs(mj - lam))),
    }
