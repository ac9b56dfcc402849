"""The arm's push in joint space: the point pusher's MPCC driven by the panda's tool tip."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from tasks.arm_pushing.clearance import (
    ClearancePair,
    add_clearance_rows,
    geom_placements,
    linearise,
    screen_pairs,
    tip_clearance,
)
from tasks.arm_pushing.ik import ToolIK
from tasks.arm_pushing.model import TIP_SITE, ArmPushingModel
from tasks.arm_pushing.scenarios import Scenario, check_reachable
from tasks.pushing import PUSHER_GEOM, build_problem, face, solve_options, square
from tasks.pushing import Scenario as PushScenario
from toolkit.errors import InfeasibleError, ProblemError
from toolkit.geometry.analytic import rot2
from toolkit.task import TaskProblem

ACCEL_MAX = 10.0
"""Bound on the planned joint accelerations [rad/s^2] (the controls)."""
POSTURE_WEIGHT = 1e-4
"""Running cost weight on |q - q0|^2 [1/(rad^2 s)]: small, so that the arm's costs do not
reshape the slider's push (the closed loop re-plans it with the point pusher's costs only)."""
SPEED_SHARE = 0.25
"""Share of the joint speed limits a plan may use [-]: a push needs ~0.3 rad/s, and a fast
swing of the elbow between two nodes would cut obstacle corners there."""


def push_task(sc: Scenario, **changes) -> PushScenario:
    """The point pusher's scenario of an arm push (absolute poses, planar obstacle squares).

    A mode sequence (``sc.sequence``) takes its faces, free durations, turn bounds and
    objective from the point pusher's scenario of that name.
    """
    obs = tuple(square(x, y, h, f"obstacle_{i}")
                for i, (x, y, h, _) in enumerate(sc.absolute_obstacles()))  # fmt: skip
    fields = dict(goal=sc.absolute_goal(), start=sc.start, obstacles=obs, v_max=sc.v_max,
                  margin=sc.slider_margin)  # fmt: skip
    fields.update(changes)
    # the name ends up in casadi Function names: letters, digits, single underscores
    name = "push_" + re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9]", "_", sc.name)).strip("_")
    if sc.sequence is not None:
        from tasks.pushing import scenario as push_scenario

        return replace(push_scenario(sc.sequence, **fields), name=name)
    fields.update(faces=sc.faces, N=sc.N, duration=sc.duration)
    return PushScenario(name, **fields)


def pusher_centre(model: ArmPushingModel, pose, s, face_name: str):
    """World position (2,) [m] of the tip centre touching a face at contact coordinate s."""
    fc = face(face_name, model.params)
    local = fc.center + s * fc.t - model.params.pusher_radius * fc.n
    return pose[:2] + rot2(pose[2]) @ local


def contact_force(model: ArmPushingModel, pose, s, fn, ft, face_name: str):
    """Physical force (2,) [N] of the tip on the slider, in the world.

    The quasi-static planner's (fn, ft) set the direction and, through its force scale,
    the slider's speed; a sliding slider's wrench lies on the limit surface, so the real
    force is (fn, ft) scaled to it (fmax / sqrt(|f|^2 + (m / c)^2), smoothed at zero).
    """
    p, fc = model.params, face(face_name, model.params)
    f = fn * fc.n + ft * fc.t
    arm = fc.center + s * fc.t
    moment = arm[0] * f[1] - arm[1] * f[0]
    size = ca.sqrt(ca.sumsqr(f) + (moment / p.c) ** 2 + (0.05 * p.f_max) ** 2)
    return rot2(pose[2]) @ (f * p.f_max / size)


@dataclass
class ArmTerms:
    """The arm's symbols in the problem, for guesses and the outputs."""

    q: ca.SX
    v: ca.SX
    a: ca.SX
    tau: ca.SX
    q0: np.ndarray
    place: object


def _add_arm(prob, sc: Scenario, model: ArmPushingModel, q0: np.ndarray,
             torque_rows: bool = True) -> ArmTerms:  # fmt: skip
    """States q, v, control a, the tip on the pusher's path, torque limits, costs."""
    ph = prob.phases[0]
    xs = prob.blocks["x"].sym
    fn, ft = prob.blocks["fn"].sym, prob.blocks["ft"].sym
    nq, nv = model.robot.nq, model.robot.nv
    q = prob.state("q", nq, lb=model.q_lo, ub=model.q_hi, initial=q0)
    vlim = SPEED_SHARE * model.v_max
    v = prob.state("v", nv, lb=-vlim, ub=vlim, initial=np.zeros(nv))
    a = prob.control("a", nv, lb=-ACCEL_MAX, ub=ACCEL_MAX, guess=0.0)
    ph.ode(q, v)
    ph.ode(v, a)
    fname = sc.faces[0]
    place = geom_placements(model, q)
    tip, R_tip = place(PUSHER_GEOM)  # the tip site is aligned with the hand
    axis = R_tip[:2, 2]
    centre = pusher_centre(model, xs[:3], xs[3], fname)
    ph.equation(ca.vertcat(tip[:2] - centre, tip[2] - model.tip_height, axis))
    J = model.robot.frame_jacobian(TIP_SITE, q)[:2, :]
    force = contact_force(model, xs[:3], xs[3], fn, ft, fname)
    tau = model.robot.rnea(q, v, a) + J.T @ force
    if torque_rows:
        ph.constraint(tau, -model.effort, model.effort)
    ph.running_cost(1e-3 * ca.sumsqr(a) + POSTURE_WEIGHT * ca.sumsqr(q - q0))
    prob.terminal_cost(10.0 * ca.sumsqr(v))
    return ArmTerms(q, v, a, tau, q0, place)


def planned_torques(plan, sc: Scenario, model: ArmPushingModel) -> np.ndarray:
    """Joint torques rnea(q, v, a) + J^T f of a plan per interval (N, 7) [N m] (numeric)."""
    q, v, a = plan.x("q")[1:], plan.x("v")[1:], plan.u("a")
    x, fn, ft = plan.x("x")[1:], plan.u("fn")[:, 0], plan.u("ft")[:, 0]
    out = []
    for k in range(len(a)):
        f = np.array(contact_force(model, ca.DM(x[k, :3]), x[k, 3], fn[k], ft[k],
                                   sc.faces[0])).ravel()  # fmt: skip
        J = model.robot.frame_jacobian(TIP_SITE, q[k])[:2]
        out.append(model.robot.rnea(q[k], v[k], a[k]) + J.T @ f)
    return np.array(out)


def initial_configuration(sc: Scenario, model: ArmPushingModel, ik: ToolIK | None = None):
    """Joint angles [rad] with the tip touching the first face's centre at the start."""
    ik = ik or ToolIK(model)
    c = np.array(pusher_centre(model, ca.DM(sc.start), 0.0, sc.faces[0])).ravel()
    return ik.solve(np.r_[c, model.tip_height])


def arm_guess(sc: Scenario, model: ArmPushingModel, x_guess: np.ndarray, q0, ik: ToolIK):
    """q, v, a guesses: IK along the guessed slider path (contact at the face centre)."""
    pts = [np.r_[np.array(pusher_centre(model, ca.DM(x[:3]), 0.0, sc.faces[0])).ravel(),
                 model.tip_height] for x in x_guess]  # fmt: skip
    qg = ik.path(pts, q_ref=q0)
    h = sc.duration / sc.N
    vg = np.gradient(qg, h, axis=0)
    return {"q": qg, "v": vg, "a": np.diff(vg, axis=0) / h}


def build(scenario: Scenario, model: ArmPushingModel) -> TaskProblem:
    """The task contract's builder: :func:`build_parts` with its defaults, without the pairs.

    Args:
        scenario: the push.
        model: its model (``load_model(scenario)``).
    """
    return build_parts(scenario, model)[0]


def build_parts(
    scenario: Scenario,
    model: ArmPushingModel,
    pairs: list[ClearancePair] | None = None,
    guess: dict | None = None,
    torque_rows: bool = True,
) -> tuple[TaskProblem, list[ClearancePair]]:
    """The push in joint space, its guess and solve options, and the clearance pairs.

    States: the point pusher's (slider pose, contact coordinate) and the arm's q [rad],
    v [rad/s]; controls: joint accelerations a [rad/s^2] and the contact force; at every
    node the tool tip sits on the pusher's planned path at the slider's mid-height with the
    tool vertical, and the torques rnea(q, v, a) + J^T f stay within the motors' limits.
    Clearance rows (Coal signed distance) for the arm-object ``pairs``; by default the pairs
    that come within ``scenario.screen_distance`` on the guess.

    Args:
        scenario: the push.
        model: its model (``load_model(scenario)``).
        pairs: clearance pairs (None: screened on the guess; [] for none).
        guess: guess overriding the straight-line IK guess (e.g. a plan's trajectories).
        torque_rows: add the torque-limit rows (they triple the build and solve times;
            :func:`tasks.arm_pushing.solve.plan` adds them only when a plan needs them).

    Raises:
        InfeasibleError: a goal outside the region, a start or goal inside an obstacle, or
            a start the tool cannot reach.
        ProblemError: inconsistent settings (several faces are not supported yet).
    """
    if len(scenario.faces) != 1:
        raise ProblemError("the arm pushes on one face per plan (mode sequences: not yet)")
    check_reachable(scenario)
    push = push_task(scenario)
    prob, g = build_problem(push, model.params)
    prob.blocks["x"].initial[3] = 0.0  # the tool starts at the face centre
    ik = ToolIK(model)
    q0 = initial_configuration(scenario, model, ik)
    d0 = tip_clearance(model, q0)
    if d0 < scenario.margin:
        raise InfeasibleError(f"the tool's start is {d0:.3f} m from an obstacle (needs >= "
                              f"{scenario.margin} m)")  # fmt: skip
    arm = _add_arm(prob, scenario, model, q0, torque_rows)
    g["x"][:, 3] = 0.0
    g.update(arm_guess(scenario, model, g["x"], q0, ik))
    if guess is not None:
        g.update(guess)
    if pairs is None:
        pairs = screen_pairs(model, scenario, g["q"], g["x"]) if scenario.link_clearance else []
    xs = prob.blocks["x"].sym
    add_clearance_rows(prob, prob.phases[0], model, pairs, arm.place, xs, scenario.margin)
    signals = linearise(model, pairs, g["q"], g["x"], scenario.screen_distance) if pairs else None
    return TaskProblem(prob, guess=g, signals=signals, solve_options=solve_options()), pairs
