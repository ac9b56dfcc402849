"""Initial guesses of the routing problem: from the layout's geometry, or traced in MuJoCo."""

from __future__ import annotations

import numpy as np

from tasks.belt_drive.geometry import belt_pulley_gap
from tasks.belt_drive.keypoints import KeypointBelt
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.path_guess import eased_path, hand_waypoints, keypoint_guess
from tasks.belt_drive.routing import spread_routing_path, trace_vertices
from tasks.belt_drive.tuning import A_MAX, GAP_SCALE, V_KEY
from toolkit.errors import ProblemError
from toolkit.problem import Problem

#: Sample step of the scripted path the guess is interpolated from [s].
SCRIPT_DT = 0.01
#: A keypoint this close to the table [m] carries its weight on it in the guess.
ON_TABLE = 2e-3


def _scripted_hands(prob: Problem, model: BeltModel, belt: KeypointBelt):
    """Node times [s] of the plan and the scripted hand positions (T, 2, 3) [m] at them.

    The scripted path's "over" part (up to the end of the carry beyond pulley 2, its sample
    farthest out in x) is time-scaled onto phase "over", the rest up to the release onto "wrap".
    """
    ts, ps, release, grasp = spread_routing_path(model, k=belt.grasp_vertices[0], dt=SCRIPT_DT)
    if grasp != belt.grasp_vertices:
        raise ProblemError(f"scripted grasp {grasp} != task grasp {belt.grasp_vertices}")
    t_over = ts[int(np.argmax(ps[:, 0, 0]))]
    (p1, p2), (T1, T2) = prob.phases, (ph.duration for ph in prob.phases)
    plan_t = np.concatenate([np.linspace(0, T1, p1.N + 1), T1 + np.linspace(0, T2, p2.N + 1)[1:]])
    st = np.where(
        plan_t <= T1,
        plan_t / T1 * t_over,
        t_over + (plan_t - T1) / T2 * (release - t_over),
    )
    hands = np.stack([np.stack([np.interp(st, ts, ps[:, h, j]) for j in range(3)], 1)
                      for h in range(2)], 1)  # fmt: skip
    return plan_t, hands


def _contacts(name: str, kp: np.ndarray, model: BeltModel, belt: KeypointBelt) -> dict:
    """Gaps and forces of one phase at the interval ends' keypoints kp (N, K, 3) [m].

    Springs get their slack (no tension), keypoints on the table carry their weight there,
    pulley forces are zero.
    """
    free = belt.free
    d = np.linalg.norm(np.roll(kp, -1, axis=1) - kp, axis=2)
    gz = kp[:, free, 2] - model.table_z - model.vertex_radius
    m = belt.free_mass / belt.free_mass.max()
    gn = np.array(
        [[[float(belt_pulley_gap(p[j], model, pul)) for pul in model.pulleys] for j in free]
         for p in kp]
    ).reshape(len(kp), -1)  # fmt: skip
    return {
        f"g_el_{name}": GAP_SCALE * np.maximum(belt.segment_length[None] - d, 0.0),
        f"f_el_{name}": np.zeros_like(d),
        f"g_z_{name}": GAP_SCALE * np.maximum(gz, 0.0),
        f"f_z_{name}": np.where(gz < ON_TABLE, m[None], 0.0),
        f"g_n_{name}": GAP_SCALE * np.maximum(gn, 0.0),
        f"f_n_{name}": np.zeros_like(gn),
    }


def scripted_guess(prob: Problem, model: BeltModel, belt: KeypointBelt) -> dict:
    """Initial guess: the hand-scripted routing, time-scaled to the phases, traced in MuJoCo.

    The hands follow the scripted path; keypoints are the MuJoCo belt vertices along it;
    velocities and controls are finite differences (clipped to their bounds); forces and gaps
    are evaluated on those positions.

    Args:
        prob: The routing problem (phases "over" and "wrap").
        model: The belt model.
        belt: The keypoint belt of the problem.

    Returns:
        ``{"phases": {name: {variable: values}}}``.
    """
    plan_t, hands = _scripted_hands(prob, model, belt)
    trace = trace_vertices(model, plan_t, hands, belt.grasp_vertices, belt.vertices)
    return _assemble(prob, model, belt, hands, trace)


def _node_times(prob: Problem) -> np.ndarray:
    """Node times [s] of the plan, phases joined (durations: fixed or their guesses)."""
    out, t0 = [np.zeros(1)], 0.0
    for ph in prob.phases:
        T = ph.duration if ph.duration is not None else ph.duration_guess
        out.append(t0 + np.linspace(0, T, ph.N + 1)[1:])
        t0 += T
    return np.concatenate(out)


def geometric_guess(prob: Problem, model: BeltModel, belt: KeypointBelt) -> dict:
    """Initial guess from the layout alone (no simulation).

    The hands follow cosine-eased waypoints (:func:`hand_waypoints`): lift, carry over pulley
    2 (phase "over"), lower beyond it and pull back (phase "wrap"), time-scaled to the phases;
    the keypoints follow the belt's geometry (:func:`keypoint_guess`): the long side from its
    rest ring to tangent lines and an arc round pulley 1, the grasped strand's middle between
    the hands and finally against pulley 2's far side.

    Returns:
        ``{"phases": {name: {variable: values}}}``.
    """
    wps, k = hand_waypoints(model, belt)
    seg = np.max(np.linalg.norm(np.diff(wps, axis=0), axis=2), axis=1)
    s_over = float(seg[:k].sum() / seg.sum())
    (p1, p2) = prob.phases
    T1 = p1.duration if p1.duration is not None else p1.duration_guess
    T2 = p2.duration if p2.duration is not None else p2.duration_guess
    t = _node_times(prob)
    s = np.where(t <= T1, t / T1 * s_over, s_over + (t - T1) / T2 * (1 - s_over))
    hands = eased_path(wps, s)
    keys = keypoint_guess(model, belt, s, hands, s_over)
    return _assemble(prob, model, belt, hands, keys)


def _assemble(prob: Problem, model: BeltModel, belt: KeypointBelt, hands, trace) -> dict:
    """The guess dict from hand positions (T, 2, 3) and keypoints (T, K, 3) at the nodes."""
    free = belt.free
    guess: dict = {"phases": {}}
    k0 = 0
    for ph in prob.phases:
        idx = np.arange(k0, k0 + ph.N + 1)
        T = ph.duration if ph.duration is not None else ph.duration_guess
        h = T / ph.N
        tr = trace[idx]
        hv = np.gradient(hands[idx], h, axis=0)
        g = {
            "p": tr[:, free].reshape(len(idx), -1),
            "hand_a": hands[idx, 0],
            "hand_b": hands[idx, 1],
            "vel_a": hv[:, 0],
            "vel_b": hv[:, 1],
            "v": (np.diff(tr[:, free], axis=0) / h).reshape(ph.N, -1).clip(-V_KEY, V_KEY),
            "acc_a": (np.diff(hv[:, 0], axis=0) / h).clip(-A_MAX, A_MAX),
            "acc_b": (np.diff(hv[:, 1], axis=0) / h).clip(-A_MAX, A_MAX),
        }
        kp = np.array(tr[1:])
        kp[:, 0], kp[:, belt.hand_b] = hands[idx[1:], 0], hands[idx[1:], 1]
        guess["phases"][ph.name] = g | _contacts(ph.name, kp, model, belt)
        k0 += ph.N
    return guess
