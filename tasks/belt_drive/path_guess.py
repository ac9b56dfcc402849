"""Initial guess of the routing from the layout alone: hand waypoints and the belt's geometry."""

from __future__ import annotations

import math

import numpy as np

from tasks.belt_drive.keypoints import KeypointBelt, release_spread
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.tuning import STRAND_MARGIN

#: Height of the carry above pulley 2's flange [m].
LIFT = 0.03
#: How far beyond pulley 2's rim the loop is carried and lowered [m].
BEYOND = 0.05
#: Height of the hands above the table when lowered [m].
LOW = 0.012
#: Forward step of the hands while lifting the loop off the table [m].
LEAD_IN = 0.02
#: Half distance of the carrying hands as a share of the grasped strand (0.5: taut).
CARRY_SHARE = 0.5
#: Forward/backward follow-the-leader sweeps per node of the long side.
DRAG_SWEEPS = 4
#: Clearance of the long side's strands to pulley 2's flange while it is carried over [m].
SIDE_CLEAR = 0.012


class Frame:
    """The layout's frame: origin at pulley 1, u along the line of centres, w to its left."""

    def __init__(self, model: BeltModel):
        c2 = model.pulleys[1].center - model.pulleys[0].center
        self.origin = model.pulleys[0].center
        self.eu = c2 / np.linalg.norm(c2)
        self.ew = np.array([-self.eu[1], self.eu[0]])
        self.D = float(np.linalg.norm(c2))

    def world(self, u, w, z) -> np.ndarray:
        """World points (..., 3) [m] from frame coordinates [m]."""
        u, w, z = np.broadcast_arrays(np.asarray(u, float), np.asarray(w, float), np.asarray(z))
        xy = self.origin + u[..., None] * self.eu + w[..., None] * self.ew
        return np.concatenate([xy, z[..., None]], axis=-1)

    def local(self, p) -> np.ndarray:
        """Frame coordinates (..., 3) of world points [m]."""
        p = np.asarray(p, float)
        d = p[..., :2] - self.origin
        return np.stack([d @ self.eu, d @ self.ew, p[..., 2]], axis=-1)


def carry_spread(model: BeltModel, belt: KeypointBelt) -> float:
    """Half distance of the hands across the line of centres while carrying [m].

    Wide enough that the long side's strands, running from pulley 1 to the hands, pass pulley 2
    outside its flange; at most 0.45 of the grasped strand so that strand stays slack.
    """
    p1, p2 = model.pulleys
    rv, D = model.vertex_radius, Frame(model).D
    u_end = D + p2.radius + BEYOND
    need = p2.flange_radius + rv + SIDE_CLEAR
    r1 = p1.radius + rv
    s = r1 + (need - r1) * u_end / D
    strand = float(np.sum(belt.segment_length[belt.hand_b :]))
    return float(min(max(s, CARRY_SHARE * strand), CARRY_SHARE * strand))


def hand_waypoints(model: BeltModel, belt: KeypointBelt) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints (W, 2, 3) [m] of both hands and the index of the last one of phase "over".

    Lift the two grasped vertices with their strands spread across the line of centres, carry
    them over pulley 2's flange, lower them beyond it and pull them back to its axis, each on
    its own side of it.
    """
    fr, p2 = Frame(model), model.pulleys[1]
    z0 = model.table_z
    start = fr.local(model.rest_vertices[list(belt.grasp_vertices)])
    top = z0 + p2.flange_top + LIFT
    low = z0 + LOW
    spread = carry_spread(model, belt)
    u_far = fr.D + p2.radius + BEYOND
    w_rel = release_spread(model)
    way = []
    for h, side in enumerate((1.0, -1.0)):
        u0, w0, zs = start[h]
        pts = [
            (u0, w0, zs),
            (u0 + LEAD_IN, side * spread, top),
            (u_far, side * spread, top),
            (u_far, side * spread, low),
            (fr.D, side * w_rel, low),
        ]
        way.append(fr.world(*np.array(pts).T))
    return np.stack(way, axis=1), 2


def eased_path(wps: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Positions (T, H, 3) at ``times`` along waypoints (W, H, 3), segments by path length.

    Segment i takes a share of [0, 1] proportional to its length; each is cosine-eased.
    """
    seg = np.maximum(np.max(np.linalg.norm(np.diff(wps, axis=0), axis=2), axis=1), 1e-6)
    knots = np.concatenate([[0.0], np.cumsum(seg) / seg.sum()])
    out = []
    for s in np.clip(times, 0.0, 1.0):
        i = min(int(np.searchsorted(knots, s, side="right")) - 1, len(seg) - 1)
        f = (s - knots[i]) / (knots[i + 1] - knots[i])
        e = 0.5 * (1 - math.cos(math.pi * f))
        out.append(wps[i] + e * (wps[i + 1] - wps[i]))
    return np.array(out)


def phase_lengths(model: BeltModel, belt: KeypointBelt) -> tuple[float, float]:
    """Path length [m] of the farther hand in phase "over" and in phase "wrap"."""
    wps, k = hand_waypoints(model, belt)
    seg = np.max(np.linalg.norm(np.diff(wps, axis=0), axis=2), axis=1)
    return float(seg[:k].sum()), float(seg[k:].sum())


def _long_side_final(model: BeltModel, belt: KeypointBelt, ha, hb) -> np.ndarray:
    """Long-side keypoints at the end: on hand a -> round pulley 1's back -> hand b, on the table.

    The keypoints keep their share of the strand's length along that path (the belt is slack:
    the path is shorter than the strand).
    """
    fr, p1 = Frame(model), model.pulleys[0]
    r = p1.radius + model.vertex_radius
    a, b = fr.local(ha)[:2], fr.local(hb)[:2]
    # the back of pulley 1: an arc from the side of hand a round -u to the side of hand b
    ang_a = math.atan2(a[1], a[0]) + math.acos(min(1.0, r / max(np.linalg.norm(a), r)))
    ang_b = math.atan2(b[1], b[0]) - math.acos(min(1.0, r / max(np.linalg.norm(b), r)))
    ang_b += 2 * math.pi * (ang_b < ang_a)
    arc = np.linspace(ang_a, ang_b, 24)
    pts = np.vstack([a, r * np.c_[np.cos(arc), np.sin(arc)], b])
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    lens = np.concatenate([[0.0], np.cumsum(belt.segment_length[: belt.hand_b])])
    frac = lens / lens[-1]
    uv = np.stack([np.interp(frac * cum[-1], cum, pts[:, i]) for i in range(2)], 1)
    z = np.full(len(uv), model.table_z + model.vertex_radius)
    return fr.world(uv[:, 0], uv[:, 1], z)


def _push_out(p: np.ndarray, model: BeltModel) -> np.ndarray:
    """Points (..., 3) moved radially out of the pulleys (below the flanges' tops), above table."""
    p = np.array(p, float)
    rv = model.vertex_radius
    for pul in model.pulleys:
        d = p[..., :2] - pul.center
        rho = np.linalg.norm(d, axis=-1, keepdims=True)
        r = pul.flange_radius + rv + 0.003
        low = p[..., 2:3] < model.table_z + pul.flange_top + rv
        inside = (rho < r) & low
        p[..., :2] = np.where(inside, pul.center + d / np.maximum(rho, 1e-9) * r, p[..., :2])
    p[..., 2] = np.maximum(p[..., 2], model.table_z + rv)
    return p


def _drag(chain: np.ndarray, lengths: np.ndarray, model: BeltModel) -> None:
    """Follow the leader in place: points 1.. of chain (M, 3) within their length of the last.

    A belt dragged on a table by one end: a point moves only when the belt ahead of it is
    taut, straight towards its predecessor, and stays on the table; it slides round the
    pulleys (pushed out radially).
    """
    for j in range(1, len(chain)):
        d = chain[j] - chain[j - 1]
        dist = float(np.linalg.norm(d))
        if dist > lengths[j - 1]:
            chain[j] = chain[j - 1] + d * (lengths[j - 1] / dist)
        chain[j, 2] = model.table_z + model.vertex_radius
        chain[j] = _push_out(chain[j], model)


def keypoint_guess(
    model: BeltModel, belt: KeypointBelt, s: np.ndarray, hands: np.ndarray, t_over: float
) -> np.ndarray:
    """Keypoints (T, K, 3) [m] of the guess: the belt dragged on the table by the hands.

    From its rest ring, each node moves the long side's keypoints only as far as the belt
    ahead of them pulls (follow the leader from both hands, sliding round the pulleys, slack
    parts left where they lie: the table's friction); the grasped strand's middle runs between
    the hands, ahead of them beyond pulley 2's flange in phase "over", and ends against pulley
    2's far side in phase "wrap".

    Args:
        model: The belt model.
        belt: The keypoint belt.
        s: (T,) progress of the hand path in [0, 1].
        hands: (T, 2, 3) hand positions [m].
        t_over: Progress at the end of phase "over".
    """
    fr, p2 = Frame(model), model.pulleys[1]
    z0, rv = model.table_z, model.vertex_radius
    K, hb = belt.n, belt.hand_b
    seg = belt.segment_length
    out = np.zeros((len(s), K, 3))
    cur = model.rest_vertices[belt.vertices].copy()
    half = 0.5 * float(seg[hb:].sum())
    mid_over = fr.world(fr.D + p2.flange_radius + rv + STRAND_MARGIN + 0.01, 0.0,
                        z0 + p2.flange_top + rv + STRAND_MARGIN + 0.005)  # fmt: skip
    mid_end = fr.world(fr.D + p2.radius + rv + 0.003, 0.0, z0 + rv)
    for t in range(len(s)):
        cur[0], cur[hb] = hands[t, 0], hands[t, 1]
        # long side: from hand a forwards and from hand b backwards, meeting in the middle
        for _ in range(DRAG_SWEEPS):  # until neither end's pull stretches the other's chain
            fwd = cur[:hb].copy()
            _drag(fwd, seg[: hb - 1], model)
            cur[:hb] = fwd
            back = cur[hb:0:-1].copy()
            _drag(back, seg[1:hb][::-1], model)
            cur[hb:0:-1] = back
        if s[t] <= t_over:
            f = 0.5 * (1 - math.cos(math.pi * s[t] / t_over))
            mid = (1 - f) * model.rest_vertices[belt.vertices[-1]] + f * mid_over
            mid[2] = max(mid[2], min(hands[t, :, 2].mean() - 0.005, mid_over[2]))
        else:
            f = 0.5 * (1 - math.cos(math.pi * (s[t] - t_over) / (1 - t_over)))
            mid = (1 - f) * mid_over + f * mid_end
        cur[-1] = mid
        for _ in range(DRAG_SWEEPS * 3):  # the middle within half the strand of both hands
            for h in (0, hb):
                d = cur[-1] - cur[h]
                if np.linalg.norm(d) > half:
                    cur[-1] = cur[h] + d * (half / np.linalg.norm(d))
        out[t] = cur
    return out


def seat_radii(model: BeltModel, belt: KeypointBelt) -> tuple[float, float]:
    """Radii [m] of the circles the seated keypoints lie on round pulley 1 and pulley 2.

    A taut keypoint polygon whose chords touch a pulley at their midpoints has its keypoints
    at hypot(r + r_v, L / 2) from the axis, L the segment's length: a long-side segment on
    pulley 1, the grasped strand's on pulley 2.
    """
    rv, (p1, p2) = model.vertex_radius, model.pulleys
    seg = belt.segment_length
    return (
        math.hypot(p1.radius + rv, 0.5 * float(seg[: belt.hand_b].max())),
        math.hypot(p2.radius + rv, 0.5 * float(seg[belt.hand_b :].max())),
    )


def seat_extension(model: BeltModel) -> float:
    """Tensioner extension [m] at which the identified belt is taut round both pulleys."""
    travel = model.scenario.tensioner_travel
    D, L = Frame(model).D, model.keypoints.belt_length
    lo, hi = 0.0, travel
    if model.taut_length(D + hi) <= L:
        return hi
    if model.taut_length(D) >= L:
        return 0.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if model.taut_length(D + mid) < L else (lo, mid)
    return 0.5 * (lo + hi)


def seated_keypoints(
    model: BeltModel,
    belt: KeypointBelt,
    extension: float,
    radii: tuple[float, float] | None = None,
) -> np.ndarray:
    """Keypoints (K, 3) [m] of the seated belt: on the tangent lines and arcs round both pulleys.

    Pulley 2 stands ``extension`` beyond its retracted stop; the strand's middle keypoint lies
    at pulley 2's far point and the others follow counter-clockwise at their shares of the belt.

    Args:
        model: The belt model.
        belt: The keypoint belt.
        extension: Tensioner extension [m].
        radii: Radii of the path round pulley 1 and 2 [m] (default r + r_v).
    """
    fr, (p1, p2) = Frame(model), model.pulleys
    rv = model.vertex_radius
    ra, rb = radii or (p1.radius + rv, p2.radius + rv)
    D = fr.D + extension
    th = 0.5 * math.pi + math.asin((ra - rb) / D)
    c2 = np.array([D, 0.0])

    def arc(c, r, a0, a1):
        a = np.linspace(a0, a1, 60)
        return c + r * np.c_[np.cos(a), np.sin(a)]

    pts = np.vstack([arc(c2, rb, 0.0, th), arc(np.zeros(2), ra, th, 2 * math.pi - th),
                     arc(c2, rb, 2 * math.pi - th, 2 * math.pi)])  # fmt: skip
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    seg = belt.segment_length
    along = np.concatenate([[seg[-1]], seg[-1] + np.cumsum(seg[:-1])])  # keypoint j from middle
    along = along / seg.sum() * cum[-1]
    along[-1] = 0.0
    uv = np.stack([np.interp(along, cum, pts[:, i]) for i in range(2)], 1)
    return fr.world(uv[:, 0], uv[:, 1], np.full(len(uv), model.table_z + rv))
