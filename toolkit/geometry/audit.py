"""Clearance audit of a finished trajectory: Coal distances sampled finer than the plan's grid."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field

import coal
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from toolkit.errors import DataError, GeometryError
from toolkit.geometry.distance import distance_request, query
from toolkit.geometry.shapes import CollisionBody, Obstacle

MIN_FACTOR = 10


@dataclass
class PairClearance:
    """Minimum signed distance of one body–obstacle pair over the trajectory.

    Attributes:
        body: body name.
        obstacle: obstacle name.
        min_distance: minimum signed distance [m] (negative: penetration).
        time: time of the minimum [s].
        point_body: witness point on the body at that time (3,) [m].
        point_obstacle: witness point on the obstacle (3,) [m].
    """

    body: str
    obstacle: str
    min_distance: float
    time: float
    point_body: list
    point_obstacle: list


@dataclass
class ClearanceReport:
    """Result of a clearance audit.

    Attributes:
        pairs: one :class:`PairClearance` per body–obstacle pair.
        n_samples: number of sample times.
        plan_dt: smallest interval of the input time grid [s].
        sample_dt: largest interval between sample times [s].
        factor: sub-samples per grid interval (>= 10).
        tolerance: penetration tolerated by :attr:`ok` [m].
    """

    pairs: list[PairClearance]
    n_samples: int
    plan_dt: float
    sample_dt: float
    factor: int
    tolerance: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def min_distance(self) -> float:
        """Smallest signed distance over all pairs [m] (inf with no pairs)."""
        return min((p.min_distance for p in self.pairs), default=float("inf"))

    @property
    def worst(self) -> PairClearance | None:
        """The pair with the smallest clearance."""
        return min(self.pairs, key=lambda p: p.min_distance, default=None)

    @property
    def ok(self) -> bool:
        """True when no pair penetrates deeper than the tolerance."""
        return self.min_distance >= -self.tolerance

    def to_dict(self) -> dict:
        """JSON-serialisable summary."""
        w = self.worst
        return {
            "ok": self.ok,
            "min_distance": self.min_distance,
            "worst_pair": None if w is None else [w.body, w.obstacle],
            "n_samples": self.n_samples,
            "plan_dt": self.plan_dt,
            "sample_dt": self.sample_dt,
            "factor": self.factor,
            "tolerance": self.tolerance,
            "pairs": [asdict(p) for p in self.pairs],
            **self.extra,
        }


@dataclass
class PoseTrack:
    """Pose of one shape over time: a callable ``t -> (p, R)`` or a sampled time series.

    Time series are interpolated linearly in position and by slerp in rotation.

    Attributes:
        name: body name.
        shape: Coal geometry.
        fn: callable t [s] -> (p (3,) [m], R (3, 3)), or None.
        times: (K,) sample times [s] (with positions/rotations).
        positions: (K, 3) [m].
        rotations: (K, 3, 3), or None for identity.
    """

    name: str
    shape: coal.CollisionGeometry
    fn: Callable | None = None
    times: np.ndarray | None = None
    positions: np.ndarray | None = None
    rotations: np.ndarray | None = None

    def __post_init__(self):
        if self.fn is None:
            if self.times is None or self.positions is None:
                raise DataError(f"track '{self.name}': give fn or times + positions")
            self.times = check_times(self.times, f"track '{self.name}' times")
            K = len(self.times)
            self.positions = np.asarray(self.positions, dtype=float)
            if self.positions.shape != (K, 3) or not np.all(np.isfinite(self.positions)):
                raise DataError(f"track '{self.name}': positions must be finite ({K}, 3)")
            if self.rotations is not None:
                R = np.asarray(self.rotations, dtype=float)
                if R.shape != (K, 3, 3):
                    raise DataError(f"track '{self.name}': rotations must be ({K}, 3, 3)")
                self._slerp = Slerp(self.times, Rotation.from_matrix(R))

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Poses at times t: positions (S, 3) [m] and rotations (S, 3, 3)."""
        t = np.asarray(t, dtype=float)
        if self.fn is not None:
            out = [self.fn(float(ti)) for ti in t]
            return (np.array([np.asarray(p, float).ravel() for p, _ in out]),
                    np.array([np.asarray(R, float) for _, R in out]))  # fmt: skip
        tc = np.clip(t, self.times[0], self.times[-1])
        P = np.column_stack([np.interp(tc, self.times, self.positions[:, i]) for i in range(3)])
        if self.rotations is None:
            return P, np.broadcast_to(np.eye(3), (len(t), 3, 3))
        return P, self._slerp(tc).as_matrix()


def check_times(times, what: str = "times") -> np.ndarray:
    """Validate a strictly increasing, finite 1-D time grid [s]."""
    t = np.asarray(times, dtype=float).ravel()
    if t.size < 2 or not np.all(np.isfinite(t)):
        raise DataError(f"{what}: need at least 2 finite time stamps")
    if np.any(np.diff(t) <= 0):
        raise DataError(f"{what}: time stamps must be strictly increasing")
    return t


def sample_times(grid, factor: int = MIN_FACTOR) -> np.ndarray:
    """Sample times: every grid interval split into ``factor`` equal sub-intervals.

    Raises:
        GeometryError: factor < 10 (the audit must be at least 10x finer than the plan).
    """
    if int(factor) < MIN_FACTOR:
        raise GeometryError(f"audit factor must be >= {MIN_FACTOR}, got {factor}")
    g = check_times(grid, "plan time grid")
    s = np.linspace(0.0, 1.0, int(factor) + 1)[:-1]
    return np.r_[(g[:-1, None] + np.diff(g)[:, None] * s[None, :]).ravel(), g[-1]]


def audit_tracks(
    tracks: Sequence[PoseTrack],
    obstacles: Sequence[Obstacle],
    grid,
    factor: int = MIN_FACTOR,
    tolerance: float = 0.0,
) -> ClearanceReport:
    """Minimum signed distance of every track–obstacle pair, sampled ``factor``x finer.

    Args:
        tracks: the moving shapes.
        obstacles: fixed obstacles.
        grid: the plan's time grid [s] (its nodes); sampling subdivides each interval.
        factor: sub-samples per interval, >= 10.
        tolerance: penetration depth [m] still reported as ``ok``.
    """
    if not tracks or not obstacles:
        raise GeometryError("audit needs at least one body and one obstacle")
    ts = sample_times(grid, factor)
    g = np.asarray(grid, dtype=float).ravel()
    req = distance_request()
    pairs = []
    for tr in tracks:
        P, R = tr.at(ts)
        for ob in obstacles:
            best = None
            for k in range(len(ts)):
                r = query(tr.shape, P[k], R[k], ob.shape, ob.position, ob.rotation, req)
                if best is None or r.distance < best[0]:
                    best = (r.distance, ts[k], r.point1, r.point2)
            d, t, w1, w2 = best
            pairs.append(PairClearance(tr.name, ob.name, d, float(t), w1.tolist(), w2.tolist()))
    return ClearanceReport(
        pairs, len(ts), float(np.min(np.diff(g))), float(np.max(np.diff(ts))), int(factor),
        float(tolerance),
    )  # fmt: skip


def audit_trajectory(
    bodies: Sequence[CollisionBody],
    obstacles: Sequence[Obstacle],
    times,
    q,
    factor: int = MIN_FACTOR,
    tolerance: float = 0.0,
) -> ClearanceReport:
    """Clearance audit of a configuration trajectory q(t), interpolated linearly in q.

    Linear interpolation in q is exact for the straight segments a planner assumes between
    nodes of revolute/prismatic coordinates; for quaternion coordinates it is approximate.

    Args:
        bodies: collision bodies (poses as functions of q).
        obstacles: fixed obstacles.
        times: (K,) node times [s].
        q: (K, nq) configurations at the nodes.
        factor: sub-samples per interval, >= 10.
        tolerance: penetration depth [m] still reported as ``ok``.
    """
    t = check_times(times, "times")
    Q = np.asarray(q, dtype=float)
    if Q.ndim == 1:
        Q = Q[:, None]
    if Q.shape[0] != len(t) or not np.all(np.isfinite(Q)):
        raise DataError(f"q must be finite with {len(t)} rows (one per time), got {Q.shape}")
    ts = sample_times(t, factor)
    Qs = np.column_stack([np.interp(ts, t, Q[:, j]) for j in range(Q.shape[1])])
    tracks = []
    for b in bodies:
        if Q.shape[1] != b.nq:
            raise DataError(f"body '{b.name}' needs nq = {b.nq}, q has {Q.shape[1]} columns")
        P, R = b.pose_function().map(len(ts))(Qs.T)
        P = np.asarray(P).T
        R = np.asarray(R).reshape(3, len(ts), 3).transpose(1, 0, 2)
        tracks.append(PoseTrack(b.name, b.shape, times=ts, positions=P, rotations=R))
    return audit_tracks(tracks, obstacles, t, factor, tolerance)


def audit_plan(plan, bodies, obstacles, state: str = "q", factor: int = MIN_FACTOR,
               tolerance: float = 0.0) -> ClearanceReport:  # fmt: skip
    """Clearance audit of a :class:`toolkit.plan.Plan`: q = ``plan.x(state)`` at ``plan.t()``."""
    return audit_trajectory(bodies, obstacles, plan.t(), plan.x(state), factor, tolerance)
