"""Body trajectories and markers to animate: poses over time, points and polylines."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from toolkit.errors import DataError
from toolkit.viz.common import safe_name
from toolkit.viz.scene import SceneModel


@dataclass(eq=False)
class BodyTrajectory:
    """World poses of bodies over time, e.g. from a MuJoCo rollout (d.xpos/d.xquat) or a plan.

    Attributes:
        times: (T,) increasing sample times [s].
        positions: Body name → (T, 3) world positions [m].
        quaternions: Body name → (T, 4) world orientations (w, x, y, z); bodies missing here
            keep their initial orientation.
        name: Name of the copy in the viewer (path element).
    """

    times: np.ndarray
    positions: dict[str, np.ndarray]
    quaternions: dict[str, np.ndarray] = field(default_factory=dict)
    name: str = "rollout"

    def __post_init__(self) -> None:
        self.times = np.asarray(self.times, dtype=float).ravel()
        T = self.times.size
        if T == 0 or not np.all(np.isfinite(self.times)) or np.any(np.diff(self.times) < 0):
            raise DataError(f"trajectory {self.name!r}: times must be finite and non-decreasing")
        self.name = safe_name(self.name, "trajectory")
        for what, data, width in (
            ("positions", self.positions, 3),
            ("quaternions", self.quaternions, 4),
        ):
            for body, arr in list(data.items()):
                a = np.asarray(arr, dtype=float)
                if a.shape != (T, width):
                    raise DataError(
                        f"trajectory {self.name!r}: {what}[{body!r}] has shape {a.shape}, "
                        f"expected ({T}, {width})"
                    )
                if not np.all(np.isfinite(a)):
                    raise DataError(f"trajectory {self.name!r}: {what}[{body!r}] is not finite")
                if width == 4:
                    n = np.linalg.norm(a, axis=1, keepdims=True)
                    if np.any(n < 1e-9):
                        raise DataError(f"trajectory {self.name!r}: zero quaternion for {body!r}")
                    a = a / n
                data[body] = a

    @classmethod
    def from_body_arrays(
        cls,
        times: np.ndarray,
        body_names: Sequence[str],
        xpos: np.ndarray,
        xquat: np.ndarray,
        name: str = "rollout",
    ) -> BodyTrajectory:
        """From stacked MuJoCo arrays: ``xpos`` (T, nbody, 3) and ``xquat`` (T, nbody, 4)."""
        xpos, xquat = np.asarray(xpos, dtype=float), np.asarray(xquat, dtype=float)
        nb = len(body_names)
        if xpos.ndim != 3 or xpos.shape[1:] != (nb, 3) or xquat.shape != xpos.shape[:2] + (4,):
            raise DataError(
                f"xpos {xpos.shape} / xquat {xquat.shape} do not match (T, {nb}, 3) / (T, {nb}, 4)"
            )
        return cls(
            times,
            {b: xpos[:, i] for i, b in enumerate(body_names)},
            {b: xquat[:, i] for i, b in enumerate(body_names)},
            name,
        )

    @classmethod
    def from_qpos(
        cls, scene: SceneModel, times: np.ndarray, qpos: np.ndarray, name: str = "rollout"
    ) -> BodyTrajectory:
        """Body poses of every non-world body from MuJoCo kinematics of (T, nq) configurations."""
        m = scene.model
        qpos = np.asarray(qpos, dtype=float)
        if qpos.ndim != 2 or qpos.shape[1] != m.nq:
            raise DataError(f"qpos has shape {qpos.shape}, expected (T, nq={m.nq})")
        d = mujoco.MjData(m)
        xpos, xquat = np.empty((len(qpos), m.nbody, 3)), np.empty((len(qpos), m.nbody, 4))
        for k, q in enumerate(qpos):
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)
            xpos[k], xquat[k] = d.xpos, d.xquat
        return cls.from_body_arrays(times, scene.body_names[1:], xpos[:, 1:], xquat[:, 1:], name)

    @classmethod
    def from_planar(
        cls,
        times: np.ndarray,
        poses: Mapping[str, np.ndarray],
        heights: Mapping[str, float],
        name: str = "plan",
    ) -> BodyTrajectory:
        """From planar poses: body → (T, 3) of (x [m], y [m], θ [rad]) at a height z [m]."""
        pos, quat = {}, {}
        for body, xyt in poses.items():
            a = np.asarray(xyt, dtype=float)
            if a.ndim != 2 or a.shape[1] not in (2, 3):
                raise DataError(f"planar pose of {body!r} has shape {a.shape}, expected (T, 3)")
            if body not in heights:
                raise DataError(f"no height given for body {body!r}")
            pos[body] = np.column_stack([a[:, 0], a[:, 1], np.full(len(a), heights[body])])
            if a.shape[1] == 3:
                th = a[:, 2] / 2
                quat[body] = np.column_stack([np.cos(th), 0 * th, 0 * th, np.sin(th)])
        return cls(times, pos, quat, name)


@dataclass(eq=False)
class Marker:
    """Points (small spheres) or a polyline (tubes) drawn in the world frame, static or animated.

    Attributes:
        name: Path element.
        points: (K, 3) static points [m], or (T, K, 3) over ``times``; NaN hides a point (and
            the polyline segments touching it) at that time.
        times: (T,) sample times [s] for animated points, else None.
        kind: "points" or "line".
        color: RGB in [0, 1].
        radius: Sphere radius or tube radius [m].
        opacity: Opacity in [0, 1].
        closed: For "line": join the last point to the first.
    """

    name: str
    points: np.ndarray
    times: np.ndarray | None = None
    kind: str = "points"
    color: tuple[float, float, float] = (0.9, 0.1, 0.1)
    radius: float = 0.004
    opacity: float = 1.0
    closed: bool = False

    def __post_init__(self) -> None:
        self.name = safe_name(self.name, "marker")
        p = np.asarray(self.points, dtype=float)
        if self.kind not in ("points", "line"):
            raise DataError(f"marker {self.name!r}: kind must be 'points' or 'line'")
        if self.times is None:
            if p.ndim != 2 or p.shape[1] != 3:
                raise DataError(
                    f"marker {self.name!r}: static points must be (K, 3), got {p.shape}"
                )
            p = p[None]
        else:
            self.times = np.asarray(self.times, dtype=float).ravel()
            if p.ndim != 3 or p.shape[0] != self.times.size or p.shape[2] != 3:
                raise DataError(
                    f"marker {self.name!r}: animated points must be (T={self.times.size}, K, 3), "
                    f"got {p.shape}"
                )
        if self.kind == "line" and p.shape[1] < 2:
            raise DataError(f"marker {self.name!r}: a line needs at least 2 points")
        if not self.radius > 0:
            raise DataError(f"marker {self.name!r}: radius must be > 0 [m]")
        self.points = p
