"""Initial guesses of the routing problem: from the layout's geometry, or traced in MuJoCo."""

from __future__ import annotations

import numpy as np

from tasks.belt_drive.geometry import belt_pulley_gap
from tasks.belt_drive.keypoints import KeypointBelt
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.path_guess import (
    Frame,
    eased_path,
    hand_waypoints,
    keypoint_guess,
    seat_extension,
    seated_keypoints,
)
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
    p1, p2 = prob.phases[:2]
    T1, T2 = _duration(p1), _duration(p2)
    plan_t = np.concatenate([np.linspace(0, T1, p1.N + 1), T1 + np.linspace(0, T2, p2.N + 1)[1:]])
    st = np.where(
        plan_t <= T1,
        plan_t / T1 * t_over,
        t_over + (plan_t - T1) / T2 * (release - t_over),
    )
    hands = np.stack([np.stack([np.interp(st, ts, ps[:, h, j]) for j in range(3)], 1)
                      for h in range(2)], 1)  # fmt: skip
    return plan_t, hands


def _contacts(
    name: str,
    kp: np.ndarray,
    model: BeltModel,
    belt: KeypointBelt,
    keys: list[int],
    slide: np.ndarray | None = None,
) -> dict:
    """Gaps and forces of one phase at the interval ends' keypoints kp (N, K, 3) [m].

    Springs get their slack (no tension), keypoints ``keys`` on the table carry their weight
    there, pulley forces are zero; ``slide`` (N,) [m] moves pulley 2 along the line of centres.
    """
    eu = Frame(model).eu
    slide = np.zeros(len(kp)) if slide is None else slide
    centers = [[p.center for p in model.pulleys] for _ in kp]
    for n, c in enumerate(centers):
        c[1] = c[1] + slide[n] * eu
    free = keys
    d = np.linalg.norm(np.roll(kp, -1, axis=1) - kp, axis=2)
    gz = kp[:, free, 2] - model.table_z - model.vertex_radius
    m = belt.mass[free] / belt.free_mass.max()
    gn = np.array(
        [[[float(belt_pulley_gap(p[j], model, pul, center=c[q]))
           for q, pul in enumerate(model.pulleys)] for j in free]
         for p, c in zip(kp, centers, strict=True)]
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
    trace[:, 0], trace[:, belt.hand_b] = hands[:, 0], hands[:, 1]
    return _assemble(prob, model, belt, *_with_seat(prob, model, belt, trace))


def _duration(ph) -> float:
    """A phase's duration [s], or the guess of a free one."""
    return ph.duration if ph.duration is not None else ph.duration_guess


def _with_seat(prob: Problem, model: BeltModel, belt: KeypointBelt, keys: np.ndarray):
    """Keypoints (T, K, 3) [m] and slide (T,) [m] with phase "seat" (if any) appended.

    The released belt blends (cosine-eased) into the seated belt of :func:`seated_keypoints`
    while the slide goes out to :func:`seat_extension`.
    """
    slide = np.zeros(len(keys))
    if len(prob.phases) < 3:
        return keys, slide
    n = prob.phases[2].N
    ext = seat_extension(model)
    seated = seated_keypoints(model, belt, ext)
    e = 0.5 * (1 - np.cos(np.pi * np.linspace(0, 1, n + 1)[1:]))[:, None, None]
    seat = (1 - e) * keys[-1][None] + e * seated[None]
    return np.concatenate([keys, seat]), np.concatenate([slide, ext * e[:, 0, 0]])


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
    T1, T2 = _duration(prob.phases[0]), _duration(prob.phases[1])
    t = _node_times(prob)[: prob.phases[0].N + prob.phases[1].N + 1]
    s = np.where(t <= T1, t / T1 * s_over, s_over + (t - T1) / T2 * (1 - s_over))
    hands = eased_path(wps, s)
    keys = keypoint_guess(model, belt, s, hands, s_over)
    return _assemble(prob, model, belt, *_with_seat(prob, model, belt, keys))


def _seat_forces(g: dict, kp: np.ndarray, model: BeltModel, belt: KeypointBelt, slide) -> None:
    """Tension and pulley forces of phase "seat" in the guess ``g`` (in place).

    The belt's tension grows with the slide to F / 2 (the tensioner force F shared by two
    strands); each keypoint within 5 mm of a pulley takes the resultant of its two segments'
    tension there, the others none.
    """
    W = belt.force_unit
    share = slide / max(float(slide[-1]), 1e-9)
    T = 0.5 * model.scenario.tensioner_force * share
    d = np.roll(kp, -1, axis=1) - kp
    u = d / np.linalg.norm(d, axis=2, keepdims=True)
    net = np.roll(u, 1, axis=1) * -1.0 + u  # unit pull of both segments on each keypoint
    keys = sorted(belt.free + [0, belt.hand_b])
    gn = g["g_n_seat"].reshape(len(kp), len(keys), 2) / GAP_SCALE
    fn = np.zeros_like(gn)
    for i, j in enumerate(keys):
        mag = np.linalg.norm(net[:, j, :2], axis=1) * T / W
        for q in range(2):
            fn[:, i, q] = np.where(gn[:, i, q] < 5e-3, mag, 0.0)
    g["f_n_seat"] = fn.reshape(len(kp), -1)
    g["f_el_seat"] = np.repeat((T / W)[:, None], belt.n, axis=1)
    # segment midpoints: within 5 mm of a pulley they take the mean of their ends' pulls
    eu = Frame(model).eu
    mid = 0.5 * (kp + np.roll(kp, -1, axis=1))
    gc = np.zeros((len(kp), belt.n, 2))
    for n, m in enumerate(mid):
        centers = [model.pulleys[0].center, model.pulleys[1].center + slide[n] * eu]
        for q, pul in enumerate(model.pulleys):
            gc[n, :, q] = [float(belt_pulley_gap(x, model, pul, center=centers[q])) for x in m]
    pull = np.linalg.norm(net[..., :2], axis=2)
    pull = 0.5 * (pull + np.roll(pull, -1, axis=1)) * (T / W)[:, None]
    g["g_c_seat"] = (GAP_SCALE * np.maximum(gc, 0.0)).reshape(len(kp), -1)
    g["f_c_seat"] = np.where(gc < 5e-3, pull[..., None], 0.0).reshape(len(kp), -1)


def _assemble(
    prob: Problem, model: BeltModel, belt: KeypointBelt, keys: np.ndarray, slide: np.ndarray
) -> dict:
    """The guess dict from keypoints (T, K, 3) [m] (hands included) and slide (T,) [m]."""
    free = belt.free
    hands = keys[:, [0, belt.hand_b]]
    guess: dict = {"phases": {}}
    k0 = 0
    for ph in prob.phases:
        idx = np.arange(k0, k0 + ph.N + 1)
        h = _duration(ph) / ph.N
        tr = keys[idx]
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
            "slide": slide[idx, None],
            "v_slide": np.diff(slide[idx])[:, None] / h,
        }
        contact_keys = free if ph.name != "seat" else sorted(free + [0, belt.hand_b])
        guess["phases"][ph.name] = g | _contacts(
            ph.name, tr[1:], model, belt, contact_keys, slide[idx[1:]]
        )
        if ph.name == "seat":
            _seat_forces(guess["phases"][ph.name], tr[1:], model, belt, slide[idx[1:]])
        k0 += ph.N
    return guess
