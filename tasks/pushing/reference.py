"""A plan as the world-frame pusher path MuJoCo follows: PushReference and its construction."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tasks.pushing.geometry import face
from tasks.pushing.model import SliderParams
from tasks.pushing.scenarios import Scenario
from toolkit.errors import DataError, ProblemError
from toolkit.plan import Plan


@dataclass
class PushReference:
    """A planned push in the world frame, sampled on a time grid.

    Attributes:
        t: Times [s], strictly increasing, shape (K,).
        slider_pose: Planned slider (x, y, theta), (K, 3) [m, m, rad].
        pusher_xy: Planned pusher centre, (K, 2) [m].
        normal: Planned inward face normal in the world (zero when not pushing), (K, 2).
        contact: Whether the plan pushes at each time, (K,).
        phase_t0: Reference time [s] of each phase's first node (later phases start after
            the pusher's face change), by phase name; empty when not known.
    """

    t: np.ndarray
    slider_pose: np.ndarray
    pusher_xy: np.ndarray
    normal: np.ndarray
    contact: np.ndarray
    phase_t0: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, float)
        K = self.t.size
        shapes = {"slider_pose": 3, "pusher_xy": 2, "normal": 2}
        for name, n in shapes.items():
            arr = np.asarray(getattr(self, name), float)
            if arr.shape != (K, n) or not np.all(np.isfinite(arr)):
                raise DataError(f"reference {name} must be finite with shape ({K}, {n})")
            setattr(self, name, arr)
        self.contact = np.asarray(self.contact, bool).reshape(K)
        if K < 2 or np.any(np.diff(self.t) <= 0):
            raise DataError("reference times must be strictly increasing (at least 2)")

    @property
    def duration(self) -> float:
        """Length of the reference [s]."""
        return float(self.t[-1] - self.t[0])

    def sample(self, t: float | np.ndarray, name: str) -> np.ndarray:
        """Linear interpolation of a field at times t (clamped to the grid)."""
        arr = getattr(self, name)
        t = np.atleast_1d(np.asarray(t, float))
        return np.column_stack([np.interp(t, self.t, arr[:, j]) for j in range(arr.shape[1])])

    def velocity(self, t: float) -> np.ndarray:
        """Pusher velocity of the reference on the interval containing t [m/s]."""
        k = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2))
        return (self.pusher_xy[k + 1] - self.pusher_xy[k]) / (self.t[k + 1] - self.t[k])

    def contact_at(self, t: np.ndarray) -> np.ndarray:
        """Planned contact flag at times t (value of the interval containing each t)."""
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 1)
        return self.contact[k]


class _Segments:
    """Rows of a reference collected piece by piece (phases and face changes)."""

    def __init__(self) -> None:
        self.ts, self.poses, self.pushers, self.normals, self.contacts = [], [], [], [], []

    def add(self, t, pose, pusher, normal, contact) -> None:
        self.ts.append(t)
        self.poses.append(pose)
        self.pushers.append(pusher)
        self.normals.append(normal)
        self.contacts.append(contact)

    def reference(self, phase_t0: dict) -> PushReference:
        return PushReference(
            np.concatenate(self.ts), np.vstack(self.poses), np.vstack(self.pushers),
            np.vstack(self.normals), np.concatenate(self.contacts), phase_t0,
        )  # fmt: skip


def pusher_reference(
    plan: Plan,
    task: Scenario,
    params: SliderParams,
    relocation_speed: float = 0.05,
    standoff: float = 0.02,
) -> PushReference:
    """Turn a plan into the world-frame pusher path MuJoCo should follow.

    The pusher centre is the planned contact point moved out by the pusher radius along the
    face normal (the contact point already includes the rolling term of the plan). Between
    phases on different faces, the pusher backs off by `standoff`, goes round the corner and
    comes in on the next face while the slider rests (adjacent faces only).

    Args:
        plan: A solved plan of :func:`tasks.pushing.problem.build_problem` for this task.
        task: The scenario.
        params: The slider parameters the plan was made with.
        relocation_speed: Pusher speed during face changes [m/s].
        standoff: Distance from the face while changing faces [m].

    Returns:
        The reference.
    """
    used = list(dict.fromkeys(task.faces))
    r = params.pusher_radius
    thresh = 0.01 * params.f_max
    seg = _Segments()
    t0, prev, starts = 0.0, None, {}
    for ph, fname in zip(task.phase_names, task.faces, strict=True):
        fc = face(fname, params)
        x = plan.x("x", ph)
        t = plan.t(ph) - plan.t(ph)[0]
        fn = plan.u("fn", ph)[:, 0]
        s = x[:, 3 + used.index(fname)]
        local = fc.center + s[:, None] * fc.t - r * fc.n
        if prev is not None:
            t0 = _relocate(prev, (x[0], local[0], fc), t0, relocation_speed, standoff, seg)
        starts[ph] = float(t0)
        cth, sth = np.cos(x[:, 2]), np.sin(x[:, 2])
        world = x[:, :2] + np.column_stack(
            [cth * local[:, 0] - sth * local[:, 1], sth * local[:, 0] + cth * local[:, 1]]
        )
        nw = np.column_stack([cth * fc.n[0] - sth * fc.n[1], sth * fc.n[0] + cth * fc.n[1]])
        con = np.r_[fn > thresh, fn[-1] > thresh]
        start = 1 if seg.ts else 0
        seg.add(t0 + t[start:], x[start:, :3], world[start:], nw[start:], con[start:])
        t0 += t[-1]
        prev = (x[-1], local[-1], fc)
    return seg.reference(starts)


def _relocate(prev, nxt, t0: float, speed: float, standoff: float, seg: _Segments) -> float:
    """Append a pusher move from one face to an adjacent one, slider at rest; return new t0."""
    pose, a_local, fa = prev
    _, b_local, fb = nxt
    if abs(float(np.dot(fa.n, fb.n))) > 0.5:
        raise ProblemError(f"face change {fa.name} -> {fb.name}: only adjacent faces supported")
    a_out = a_local - standoff * fa.n
    b_out = b_local - standoff * fb.n
    corner = np.dot(a_out, fa.n) * fa.n + np.dot(b_out, fb.n) * fb.n
    way = [a_local, a_out, corner, b_out, b_local]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    rot = np.array([[c, -s], [s, c]])
    t = t0
    for p, q in zip(way[:-1], way[1:], strict=True):
        n_sub = 5
        dur = max(np.linalg.norm(q - p) / speed, 0.05)
        for k in range(1, n_sub + 1):
            t += dur / n_sub
            pt = p + (q - p) * k / n_sub
            seg.add(np.array([t]), pose[None, :3], (pose[:2] + rot @ pt)[None], np.zeros((1, 2)),
                    np.array([False]))  # fmt: skip
    # the first node of the next phase starts right after the approach
    return t
