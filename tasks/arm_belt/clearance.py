"""Coal clearances of both arms: against the pulleys, tensioner and table, and between the arms."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tasks.arm_belt.model import Arm, ArmBeltModel
from toolkit.geometry.distance import distance_request, query

#: Pairs closer than this on the linearisation point get an active row at that node [m].
SCREEN = 0.03
#: Geoms of the hand and fingers (the arm's parts that approach the belt and the pulleys).
GRIPPER = ("panda_hand", "panda_leftfinger", "panda_rightfinger")


@dataclass(frozen=True)
class Pair:
    """A clearance pair: geom ``body`` of arm ``arm`` and an obstacle or a geom of the other arm.

    Attributes:
        arm: Index of the arm (0 left, 1 right).
        body: Index of its Coal body in ``arm.bodies``.
        other: Index of the obstacle in ``model.obstacles``, or of the right arm's body.
        arm_arm: ``other`` is a body of the right arm (``arm`` is then 0).
    """

    arm: int
    body: int
    other: int
    arm_arm: bool = False

    def label(self, model: ArmBeltModel) -> str:
        """Readable name, e.g. ``left.panda_hand_0|pulley2_flange``."""
        a = model.arms[self.arm]
        other = (f"right.{model.arms[1].bodies[self.other].name}" if self.arm_arm
                 else model.obstacles[self.other].name)  # fmt: skip
        return f"{a.name}.{a.bodies[self.body].name}|{other}"


def all_pairs(model: ArmBeltModel) -> list[Pair]:
    """Every moving geom of each arm against every obstacle, and every left-right geom pair."""
    out = [Pair(i, b, o) for i, arm in enumerate(model.arms)
           for b in range(len(arm.bodies)) for o in range(len(model.obstacles))]  # fmt: skip
    nl, nr = len(model.arms[0].bodies), len(model.arms[1].bodies)
    return out + [Pair(0, b, o, True) for b in range(nl) for o in range(nr)]


def pose_function(arm: Arm) -> ca.Function:
    """Q -> (12 x nbodies): each body's world position and rotation (column-major), built once."""
    fn = arm.__dict__.get("_poses")
    if fn is None:
        q = ca.SX.sym("q", arm.robot.nq)
        cols = []
        for b in arm.bodies:
            p, R = b.pose_function()(q)
            cols.append(ca.vertcat(p, ca.reshape(R, 9, 1)))
        fn = ca.Function(f"poses_{arm.name}", [q], [ca.horzcat(*cols)], {"cse": True})
        arm.__dict__["_poses"] = fn
    return fn


def poses(arm: Arm, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Body positions (K, B, 3) [m] and rotations (K, B, 3, 3) along joint angles Q (K, 7)."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    fn = pose_function(arm)
    out = np.stack([np.asarray(fn(q)) for q in Q])  # (K, 12, B)
    P = out[:, :3, :].transpose(0, 2, 1)
    R = out[:, 3:, :].reshape(len(Q), 3, 3, -1, order="F").transpose(0, 3, 1, 2)
    return P, R


def _bound(model: ArmBeltModel, pair: Pair, P, k) -> float:
    """A cheap lower bound on the pair's distance at node k (bounding spheres) [m]."""
    a = model.arms[pair.arm].bodies[pair.body]
    ra = _radius(a.shape)
    if pair.arm_arm:
        b = model.arms[1].bodies[pair.other]
        gap = P[0][k, pair.body] - P[1][k, pair.other]
        return float(np.sqrt(gap @ gap)) - ra - _radius(b.shape)
    ob = model.obstacles[pair.other]
    if ob.name == "table":
        return -np.inf  # the table is large: always measured
    gap = P[pair.arm][k, pair.body] - ob.position
    return float(np.sqrt(gap @ gap)) - ra - _radius(ob.shape)


_RADII: dict[int, float] = {}


def _radius(shape) -> float:
    """Radius [m] of a sphere about the shape's origin holding it (cached per shape)."""
    r = _RADII.get(id(shape))
    if r is None:
        shape.computeLocalAABB()
        r = _RADII[id(shape)] = float(np.linalg.norm(shape.aabb_center) + shape.aabb_radius)
    return r


def _query(s1, p1, R1, s2, p2, R2):
    """Coal's signed distance [m], a failed query (-DBL_MAX) asked again, tolerances looser."""
    dq = query(s1, p1, R1, s2, p2, R2)
    if not np.isfinite(dq.distance) or dq.distance < -1.0:
        dq = query(s1, p1, R1, s2, p2, R2, distance_request(1e-6))
    return dq


def measure(model: ArmBeltModel, Qs, pairs: list[Pair], cutoff: float = SCREEN) -> list:
    """Coal queries of each pair at each node where its bounding spheres come within cutoff.

    Args:
        model: The model.
        Qs: Joint angles of the left and right arm, each (K, 7) [rad].
        pairs: The pairs.
        cutoff: Pairs whose bounding spheres are farther apart than this are not queried [m].

    Returns:
        Per pair, K entries: a :class:`toolkit.geometry.distance.DistanceQuery` with the
        bodies' poses ``(query, (p1, R1), (p2, R2))``, or None (farther than cutoff).
    """
    P, R = zip(*(poses(arm, Q) for arm, Q in zip(model.arms, Qs, strict=True)), strict=True)
    K = len(Qs[0])
    out = []
    for pair in pairs:
        a = model.arms[pair.arm].bodies[pair.body]
        row = []
        for k in range(K):
            if _bound(model, pair, P, k) > cutoff:
                row.append(None)
                continue
            pa, Ra = P[pair.arm][k, pair.body], R[pair.arm][k, pair.body]
            if pair.arm_arm:
                shape = model.arms[1].bodies[pair.other].shape
                pb, Rb = P[1][k, pair.other], R[1][k, pair.other]
            else:
                ob = model.obstacles[pair.other]
                shape, pb, Rb = ob.shape, ob.position, ob.rotation
            row.append((_query(a.shape, pa, Ra, shape, pb, Rb), (pa, Ra), (pb, Rb)))
        out.append(row)
    return out


def minimum(model: ArmBeltModel, Qs, pairs: list[Pair] | None = None) -> np.ndarray:
    """Smallest Coal clearance [m] at each node over the pairs (beyond SCREEN: SCREEN)."""
    rows = measure(model, Qs, pairs if pairs is not None else all_pairs(model))
    K = len(Qs[0])
    return np.array([min([r[k][0].distance for r in rows if r[k] is not None] or [SCREEN])
                     for k in range(K)])  # fmt: skip


def signals(rows: list, K: int) -> np.ndarray:
    """Linearisation data per pair and node: (P, K, 10) = normal, c1, c2, offset.

    Row ``n . (w2(q) - w1(q)) + offset >= margin`` with the witness points fixed on the bodies,
    ``w_i = p_i + R_i c_i`` (c in body coordinates); it equals Coal's distance at the point of
    linearisation. Pairs farther than the cutoff there get ``n = 0, offset = 1`` (inactive).
    """
    out = np.zeros((len(rows), K, 10))
    out[:, :, 9] = 1.0
    for i, row in enumerate(rows):
        for k, hit in enumerate(row):
            if hit is None or hit[0].distance > SCREEN:
                continue
            dq, (pa, Ra), (pb, Rb) = hit
            out[i, k, :3] = dq.normal
            out[i, k, 3:6] = Ra.T @ (dq.point1 - pa)
            out[i, k, 6:9] = Rb.T @ (dq.point2 - pb)
            out[i, k, 9] = 0.0
    return out


def screened(rows: list, pairs: list[Pair]) -> list[Pair]:
    """The pairs that come within SCREEN at some node."""
    return [p for p, row in zip(pairs, rows, strict=True)
            if any(h is not None and h[0].distance < SCREEN for h in row)]  # fmt: skip
