"""The planner's keypoint belt: which belt vertices are keypoints, their segments and masses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.tuning import CHORD_POINTS, HAND_MARGIN, PULL_BACK
from toolkit.errors import ProblemError
from toolkit.plan import Plan

#: Hand a holds vertex GRASP_OFFSET, hand b vertex n - GRASP_OFFSET (the smallest of these
#: whose grasped strand reaches round pulley 2, :func:`grasp_offset`): the shorter the grasped
#: strand, the more belt the long side has to reach round pulley 1 while it is carried.
GRASP_OFFSETS = tuple(range(5, 16))
GRASP_OFFSET = GRASP_OFFSETS[0]
#: Lateral clearance of a hand to pulley 2's flange at the release [m] (hand margin included).
RELEASE_REACH = 0.011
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
    return _spread(p2.flange_radius, model.hand_radius, model.vertex_radius)


def _spread(flange_radius: float, hand_radius: float, rv: float) -> float:
    """:func:`release_spread` from pulley 2's flange radius, the hand and vertex radii [m]."""
    return flange_radius + hand_radius + RELEASE_REACH - rv


def release_strand(r2: float, flange_radius: float, hand_radius: float, rv: float) -> float:
    """Shortest grasped strand [m] whose two chords reach round pulley 2 from the hands.

    At the release the hands stand beside pulley 2, clear of its flange by HAND_MARGIN and no
    farther out than PULL_BACK beyond its axis, and the strand's middle keypoint lies on the
    line of centres beyond the axis; the chords' CHORD_POINTS keep out of the core (inflated by
    the vertex radius R = r2 + r_v). A point at share f of a chord, hand H to middle (m, 0),
    is out of the core for ``m >= (sqrt(R^2 - ((1 - f) H_w)^2) - (1 - f) H_u) / f``; the strand
    is twice the chord to the nearest such middle (never nearer than R).

    Args:
        r2: Radius of pulley 2 [m].
        flange_radius: Its flange radius [m].
        hand_radius: Radius of a hand [m].
        rv: Belt vertex radius [m].
    """
    R = r2 + rv
    rho = flange_radius + hand_radius + HAND_MARGIN
    hu = min(PULL_BACK, rho)
    hw = float(np.sqrt(rho**2 - hu**2))
    m = R
    for f in CHORD_POINTS:
        a, b = (1 - f) * hu, (1 - f) * hw
        if b < R:
            m = max(m, (float(np.sqrt(R**2 - b**2)) - a) / f)
    return 2.0 * float(np.hypot(m - hu, hw))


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


def strand_need(r2: float, flange_radius: float, hand_radius: float, rv: float) -> float:
    """Length [m] the grasped strand needs at the release (:func:`grasp_offset`).

    Args:
        r2: Radius of pulley 2 [m].
        flange_radius: Its flange radius [m].
        hand_radius: Radius of a hand [m].
        rv: Belt vertex radius [m].
    """
    return max(
        2.0 * float(np.hypot(_spread(flange_radius, hand_radius, rv), r2 + rv)),
        release_strand(r2, flange_radius, hand_radius, rv),
    )


def pick_offset(n: int, spacing: float, need: float) -> int | None:
    """The grasp offset for a strand ``need`` [m] long on n vertices ``spacing`` [m] apart.

    The smallest of GRASP_OFFSETS that fits the belt (k < n / 4) and whose strand of 2k edges
    is that long, else the largest that fits; None when none fits.
    """
    fits = [k for k in GRASP_OFFSETS if 0 < k < n // 4]
    if not fits:
        return None
    return next((k for k in fits if 2 * k * spacing >= need), fits[-1])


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
