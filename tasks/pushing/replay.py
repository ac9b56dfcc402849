"""Replay a planned push in MuJoCo open loop and compare the rollout with the plan."""

from __future__ import annotations

import numpy as np

from tasks.pushing.model import PushingScene
from tasks.pushing.reference import PushReference
from tasks.pushing.sim import Controller, PusherCommand, PushingSim, Rollout, SimState


class OpenLoopController:
    """Follow the reference pusher path, pressed `press` metres into the face while pushing.

    Args:
        reference: The planned push.
        press: Extra depth along the planned face normal while the plan pushes [m]
            (compensates the PD actuator's lag and the soft contact).
    """

    def __init__(self, reference: PushReference, press: float = 0.0005) -> None:
        self.reference = reference
        self.press = float(press)

    def __call__(self, state: SimState) -> PusherCommand:
        """Return the reference command at the state's time."""
        ref, t = self.reference, state.t
        pos = ref.sample(t, "pusher_xy")[0]
        vel = ref.velocity(t) if t < ref.t[-1] else np.zeros(2)
        if ref.contact_at(np.array([t]))[0]:
            pos = pos + self.press * ref.sample(t, "normal")[0]
        return PusherCommand(pos, vel)


def replay(
    scene: PushingScene,
    reference: PushReference,
    controller: Controller | None = None,
    control_period: float = 0.01,
    settle_s: float = 0.3,
    **sim_kwargs,
) -> tuple[Rollout, dict]:
    """Roll a planned push out in MuJoCo from the plan's start and report against the plan.

    Args:
        scene: The pushing scene the plan was made for.
        reference: The planned push in the world frame.
        controller: Called every control period (default: open loop on the reference).
        control_period: Time between controller calls [s].
        settle_s: Extra time simulated after the plan ends, pusher held [s].
        **sim_kwargs: Passed to :class:`PushingSim`.

    Returns:
        The rollout and the report dict (see :func:`replay_report`).
    """
    sim = PushingSim(scene, **sim_kwargs)
    sim.reset(reference.slider_pose[0], reference.pusher_xy[0])
    ctrl = controller if controller is not None else OpenLoopController(reference)
    rollout = sim.rollout(ctrl, reference.duration + settle_s, control_period=control_period)
    return rollout, replay_report(reference, rollout)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap angles to (-pi, pi] [rad]."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def replay_report(reference: PushReference, rollout: Rollout) -> dict:
    """Compare a rollout with the plan it replays.

    Returns:
        final_position_error_m, final_heading_error_rad (at the end of the rollout vs the
        plan's final pose), rms_position_error_m (slider position over the plan's duration),
        max_penetration_m (deepest slider-obstacle overlap in MuJoCo, 0 if none),
        min_sim_clearance_m, contact_agreement (fraction of recorded steps within the plan's
        duration where MuJoCo's pusher contact equals the planned one).
    """
    within = rollout.t <= reference.t[-1] + 1e-9
    plan_pose = reference.sample(rollout.t[within], "slider_pose")
    err_xy = rollout.slider_pose[within, :2] - plan_pose[:, :2]
    final = rollout.slider_pose[-1]
    goal = reference.slider_pose[-1]
    planned_contact = reference.contact_at(rollout.t[within])
    dist = float(np.min(rollout.obstacle_distance))
    return {
        "final_position_error_m": float(np.linalg.norm(final[:2] - goal[:2])),
        "final_heading_error_rad": float(abs(wrap_angle(final[2] - goal[2]))),
        "rms_position_error_m": float(np.sqrt(np.mean(np.sum(err_xy**2, axis=1)))),
        "max_penetration_m": float(max(0.0, -dist)) if np.isfinite(dist) else 0.0,
        "min_sim_clearance_m": dist if np.isfinite(dist) else None,
        "contact_agreement": float(np.mean(planned_contact == rollout.in_contact[within])),
        "final_pose": [float(v) for v in final],
        "duration_s": float(rollout.t[-1]),
    }
