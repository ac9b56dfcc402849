"""The arms' references from a belt plan: grasp paths on the tracking grid and the belt's pull."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tasks.belt_drive import BeltModel, hand_path, keypoint_belt, keypoint_path
from toolkit.errors import ProblemError
from toolkit.plan import Plan

#: The grasp blends from the rest position of its vertex onto the planned path over this [s]
#: (as the belt replay's mocap hands do).
BLEND_S = 0.1


@dataclass(frozen=True)
class Reference:
    """What the arms track, on the tracking grid.

    Attributes:
        times: (N+1,) node times [s], from 0 to the release.
        grasp: (N+1, 2, 3) grasp points of hand a and hand b [m].
        pull: (N+1, 2, 3) planned force of the belt on each hand [N].
        grasp_vertices: Belt vertex of hand a and of hand b.
        plan_times: (T,) the belt plan's node times [s].
        plan_hands: (T, 2, 3) the belt plan's hand positions [m].
        ew: (2,) unit vector across the line of centres (towards hand a's side).
    """

    times: np.ndarray
    grasp: np.ndarray
    pull: np.ndarray
    grasp_vertices: tuple[int, int]
    plan_times: np.ndarray
    plan_hands: np.ndarray
    ew: np.ndarray

    def at(self, t: float) -> np.ndarray:
        """Grasp points (2, 3) [m] at time t (linear between the belt plan's nodes, blended)."""
        return path_at(self, t)


def path_at(ref: Reference, t: float) -> np.ndarray:
    """The belt plan's hand positions at t [s], blended from the vertices' rest positions."""
    out = np.empty((2, 3))
    for h in range(2):
        out[h] = [np.interp(t, ref.plan_times, ref.plan_hands[:, h, j]) for j in range(3)]
    return out + ref.grasp[0] - ref.plan_hands[0] if t <= 0 else out + _blend(ref, t)


def _blend(ref: Reference, t: float) -> np.ndarray:
    return (ref.grasp[0] - ref.plan_hands[0]) * max(0.0, 1.0 - t / BLEND_S)


def belt_pull(plan: Plan, belt: BeltModel) -> np.ndarray:
    """Planned force [N] of the belt on hand a and hand b at the plan's nodes, (T, 2, 3).

    Each hand's keypoint is pulled by its two springs, ``F_s u_s`` towards each neighbour
    (F_s: the spring forces of the routing, in keypoint weights; node 0 takes the first
    interval's force).
    """
    kb = keypoint_belt(belt)
    times, _ = hand_path(plan)
    keys = keypoint_path(kb, plan)[: len(times)]
    forces = []
    for ph in plan.phases:
        if ph == "seat":
            break
        f = plan.y(f"f_el_{ph}", ph)
        forces.append(f if not forces else f)
    F = np.concatenate(forces)  # (T - 1, K)
    F = np.vstack([F[:1], F])[: len(times)] * kb.force_unit
    K = kb.n
    out = np.zeros((len(times), 2, 3))
    for h, j in enumerate((0, kb.hand_b)):
        for s, other in ((j, (j + 1) % K), ((j - 1) % K, (j - 1) % K)):
            d = keys[:, other] - keys[:, j]
            u = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
            out[:, h] += F[:, s, None] * u
    return out


def reference(plan: Plan, belt: BeltModel, dt: float) -> Reference:
    """The grasp paths of a belt plan resampled every ~dt [s] up to the release.

    Raises:
        ProblemError: The plan is not a routed belt plan.
    """
    if "grasp_vertices" not in plan.meta or "over" not in plan.phases:
        raise ProblemError("arm_belt needs a belt_drive routing plan (phases over, wrap)")
    gv = tuple(int(v) for v in plan.meta["grasp_vertices"])
    pt, ph = hand_path(plan)
    N = max(4, int(np.ceil(pt[-1] / dt)))
    times = np.linspace(0.0, pt[-1], N + 1)
    pull_nodes = belt_pull(plan, belt)
    rest = belt.rest_vertices[list(gv)]
    c2 = belt.pulleys[1].center - belt.pulleys[0].center
    ew = np.array([-c2[1], c2[0]]) / np.linalg.norm(c2)
    ref = Reference(times, np.repeat(rest[None], N + 1, 0), np.zeros((N + 1, 2, 3)), gv, pt,
                    ph, ew)  # fmt: skip
    grasp = np.stack([ref.at(t) for t in times])
    pull = np.stack([[[np.interp(t, pt, pull_nodes[:, h, j]) for j in range(3)]
                      for h in range(2)] for t in times])  # fmt: skip
    grasp[0] = rest
    return Reference(times, grasp, pull, gv, pt, ph, ew)
