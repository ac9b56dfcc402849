"""The planner's keypoint belt: which belt vertices are keypoints, their segments and masses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tasks.belt_drive.grasp import (
    GRASP_OFFSET,
    GRASP_OFFSETS,
    hand_spread,
    pick_offset,
    release_strand,  # noqa: F401 (a name of this module before the grasp geometry moved)
    strand_need,
)
from tasks.belt_drive.model import BeltModel
from toolkit.errors import ProblemError
from toolkit.plan import Plan

#: Belt vertices between neighbouring keypoints on the long (slack) side of the belt. 14
#: (4-5 long-side segments, 6-7 keypoints) instead of 10 (6-7, 8-9): on the 0.2 s grid the
#: benchmark's median solve 1.4 s instead of 1.9 s (seed 0 and 1), 17 of 20 layouts under 2 s
#: instead of 12, none falling back to the fine grid (2 before), 18 of 20 routed both ways
#: (12: 19 of 20, median 2.0 / 1.7 s; docs/belt_solve.md).
KEYPOINT_STEP = 14


@dataclass(frozen=True, eq=False)
class KeypointBelt:
    """The belt as the planner sees it: keypoints joined by one-sided springs.

    Keypoint 0 and keypoint ``hand_b`` (= K - 2) are held by the hands; keypoint K - 1 is vertex
    0, the middle of the grasped strand that goes round pulley 2.

    Attributes:
        vertices: Belt vertex of each keypoint, in loop order.
        segment_length: Rest length of each segment [m] (segment s joins keypoint s and s + 1).
        segment_stiffness: Stiffness of each segment [N/m].
        mass: Mass of each keypoint [kg] (half of each adjacent span).
        free: Keypoint indices that are not held.
        force_unit: Unit of the planned forces: the weight of the heaviest free keypoint [N].
    """

    vertices: list[int]
    segment_length: np.ndarray
    segment_stiffness: np.ndarray
    mass: np.ndarray
    free: list[int]
    force_unit: float

    @property
    def n(self) -> int:
        """Number of keypoints K."""
        return len(self.vertices)

    @property
    def hand_b(self) -> int:
        """Keypoint held by hand b."""
        return self.n - 2

    @property
    def middle(self) -> int:
        """Keypoint at the middle of the grasped strand (belt vertex 0)."""
        return self.n - 1

    @property
    def grasp_vertices(self) -> tuple[int, int]:
        """Belt vertices held by hand a and hand b."""
        return self.vertices[0], self.vertices[self.hand_b]

    @property
    def free_mass(self) -> np.ndarray:
        """Mass of each free keypoint [kg], in the order of :attr:`free`."""
        return self.mass[self.free]


def keypoint_vertices(n: int, k: int = GRASP_OFFSET, step: int = KEYPOINT_STEP) -> list[int]:
    """Keypoint vertices in loop order: k, about every ``step`` vertices to n - k, then vertex 0.

    Hand a holds vertex k, hand b vertex n - k; the strand between them (through vertex 0) is
    the one that goes round pulley 2, so it gets its own keypoint at vertex 0. The long side
    is cut into round((n - 2k) / step) segments as equal as whole vertices allow.

    Args:
        n: Number of belt vertices.
        k: Grasped vertex of hand a.
        step: Vertices between keypoints on the long side (about).

    Raises:
        ProblemError: the grasp does not fit the belt.
    """
    if not 0 < k < n // 4 or step < 1:
        raise ProblemError(f"grasp vertex {k} and step {step} do not fit {n} belt vertices")
    m = max(2, round((n - 2 * k) / step))
    return [k + round(i * (n - 2 * k) / m) for i in range(m + 1)] + [0]


def release_spread(model: BeltModel) -> float:
    """Distance [m] of each hand from pulley 2's line of centres at the release (a guess)."""
    p2 = model.pulleys[1]
    return hand_spread(p2.flange_radius, model.hand_radius, model.vertex_radius)


def grasp_offset(model: BeltModel, step: int = KEYPOINT_STEP) -> int:
    """The grasp offset k whose strand (2k edges) reaches round pulley 2 from the hands.

    At the release the hands stand beside pulley 2's axis, clear of its flange, and the strand's
    middle lies against its far side: the two chords need 2 sqrt(w^2 + (r2 + r_v)^2) with
    w = :func:`release_spread`, and at least :func:`release_strand` (for a large pulley 2 the
    chords must run round its core: r2 = 0.039 m needs 0.161 m, not 0.147); the smallest of
    GRASP_OFFSETS whose strand is that long and that fits the belt.
    """
    p2, n = model.pulleys[1], model.n_vertices
    need = strand_need(p2.radius, p2.flange_radius, model.hand_radius, model.vertex_radius)
    k = pick_offset(n, model.spacing, need)
    if k is None:
        raise ProblemError(f"no grasp offset of {GRASP_OFFSETS} fits {n} belt vertices")
    return k


def keypoint_belt(
    model: BeltModel, k: int | None = None, step: int = KEYPOINT_STEP
) -> KeypointBelt:
    """The keypoint belt on a model: segment lengths and stiffnesses from the stretch test.

    A segment spanning e belt edges has rest length L e / n and stiffness EA / (L e / n), with
    the identified belt length L and axial stiffness EA; a keypoint carries half of the mass of
    each adjacent span.

    Args:
        model: The belt model.
        k: Grasp offset (default :func:`grasp_offset`).
        step: Vertices between keypoints on the long side.

    Raises:
        ProblemError: k and step do not fit the belt.
    """
    if k is None:
        k = grasp_offset(model, step)
    n = model.n_vertices
    kv = keypoint_vertices(n, k, step)
    K = len(kv)
    edges = np.array([(kv[(s + 1) % K] - kv[s]) % n for s in range(K)], dtype=float)
    seg_len = model.keypoints.belt_length * edges / n
    mass = model.belt_mass * 0.5 * (edges + np.roll(edges, 1)) / n
    free = [j for j in range(K) if j not in (0, K - 2)]
    return KeypointBelt(
        vertices=kv,
        segment_length=seg_len,
        segment_stiffness=model.keypoints.axial_stiffness / seg_len,
        mass=mass,
        free=free,
        force_unit=float(np.max(mass[free])) * model.gravity,
    )


def hand_path(plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """Node times [s] and hand positions (T, 2, 3) [m] of a plan, up to the release.

    The release is the end of phase "wrap"; a phase "seat" after it (the hands let go, the
    tensioner seats the belt) is not part of the hands' path.
    """
    n = len(plan.t())
    if "seat" in plan.phases:
        n -= plan.grid["seat"]
    hands = np.stack([plan.x("hand_a"), plan.x("hand_b")], axis=1)
    return plan.t()[:n], hands[:n]


def keypoint_path(belt: KeypointBelt, plan: Plan) -> np.ndarray:
    """Keypoint positions (T, K, 3) [m] of a plan, in loop order (hands included)."""
    p = plan.x("p").reshape(len(plan.t()), -1, 3)
    out = np.zeros((p.shape[0], belt.n, 3))
    out[:, belt.free] = p
    out[:, 0] = plan.x("hand_a")
    out[:, belt.hand_b] = plan.x("hand_b")
    return out
