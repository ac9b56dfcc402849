"""Animated meshcat playback of body trajectories (rollout + translucent plan ghosts) to HTML."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mtf
import mujoco
import numpy as np
from meshcat.animation import Animation, AnimationClip, AnimationTrack

from toolkit.errors import DataError, FrameError
from toolkit.viz.common import atomic_write_bytes, safe_name
from toolkit.viz.scene import SceneModel, draw_scene, load_scene, material
from toolkit.viz.session import meshcat_session, static_html

ROOT = "scene"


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


@dataclass(frozen=True)
class CameraView:
    """Where the camera looks from (z up).

    Attributes:
        azimuth_deg: Direction from the target to the camera in the xy-plane, from +x [deg].
        elevation_deg: Angle above the horizontal [deg].
        distance: Camera distance [m]; None frames the content.
        target: Look-at point [m]; None uses the centre of the content.
    """

    azimuth_deg: float = -75.0
    elevation_deg: float = 45.0
    distance: float | None = None
    target: tuple[float, float, float] | None = None


def _tube_frames(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, three.js quaternion (x, y, z, w) and scale of unit y-tubes from a to b."""
    mid, d = (a + b) / 2, b - a
    length = np.linalg.norm(d, axis=-1)
    u = d / np.maximum(length, 1e-12)[..., None]
    # rotation taking +y onto u: axis y x u, w = 1 + y.u (normalised)
    q = np.stack([u[..., 2], np.zeros_like(length), -u[..., 0], 1 + u[..., 1]], -1)
    flip = q[..., 3] < 1e-9
    q[flip] = [1.0, 0.0, 0.0, 0.0]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    scale = np.stack([np.ones_like(length), np.maximum(length, 1e-6), np.ones_like(length)], -1)
    return mid, q, scale


def _clip(tracks: dict[str, tuple[str, np.ndarray, list]], fps: float) -> AnimationClip:
    clip = AnimationClip(fps=fps)
    for prop, (jstype, frames, values) in tracks.items():
        clip.tracks[prop] = AnimationTrack(prop, jstype, list(map(float, frames)), values)
    return clip


def _sample(times: np.ndarray, max_rate: float) -> np.ndarray:
    """Pick sample indices at most ``max_rate`` per second apart, always keeping the last."""
    keep, last = [0], times[0]
    for k in range(1, len(times)):
        if times[k] - last >= 1.0 / max_rate - 1e-12:
            keep.append(k)
            last = times[k]
    if keep[-1] != len(times) - 1:
        keep.append(len(times) - 1)
    return np.array(keep)


def _draw_tubes(
    vis: meshcat.Visualizer,
    anim: Animation,
    a: np.ndarray,
    b: np.ndarray,
    frames: np.ndarray | None,
    radius: float,
    mat_args: tuple,
    fps: float,
    prefix: str = "seg",
) -> None:
    """Tubes between point arrays a, b of shape (T, E, 3) (T = 1 when ``frames`` is None)."""
    mid, q, scale = _tube_frames(a, b)
    hidden = ~(np.isfinite(a).all(-1) & np.isfinite(b).all(-1))
    for e in range(a.shape[1]):
        node = vis[f"{prefix}{e}"]  # animated group; the shape is a child (see _draw_points)
        node["tube"].set_object(mg.Cylinder(1.0, radius), material(*mat_args))
        k0 = int(np.argmax(~hidden[:, e])) if (~hidden[:, e]).any() else 0
        if np.isfinite(q[k0, e]).all():
            T = mtf.quaternion_matrix(np.roll(q[k0, e], 1)) @ np.diag(np.r_[scale[k0, e], 1.0])
            T[:3, 3] = mid[k0, e]
        else:
            T = np.eye(4)
        node.set_transform(T)
        if frames is None:
            if hidden[0, e]:
                node.set_property("visible", False)
            continue
        m_ = _fill_hidden(mid[:, e], hidden[:, e])
        q_ = _fill_hidden(q[:, e], hidden[:, e])
        s_ = _fill_hidden(scale[:, e], hidden[:, e])
        tracks = {
            "position": ("vector3", frames, m_.tolist()),
            "quaternion": ("quaternion", frames, q_.tolist()),
            "scale": ("vector3", frames, s_.tolist()),
        }
        if hidden[:, e].any():
            tracks["visible"] = ("boolean", frames, [bool(v) for v in ~hidden[:, e]])
        anim.clips[node.path] = _clip(tracks, fps)


def _fill_hidden(x: np.ndarray, hidden: np.ndarray) -> np.ndarray:
    """Replace hidden (NaN) samples by the nearest earlier valid one (or the first valid)."""
    x = np.array(x, dtype=float)
    if not hidden.any():
        return x
    valid = np.flatnonzero(~hidden)
    if valid.size == 0:
        x[:] = 0.0
        if x.shape[-1] == 4:
            x[:, 3] = 1.0
        return x
    idx = np.maximum.accumulate(np.where(~hidden, np.arange(len(x)), -1))
    idx[idx < 0] = valid[0]
    return x[idx]


def _body_world_points(
    scene: SceneModel, traj: BodyTrajectory | None, bodies: Sequence[str], offsets: np.ndarray
) -> np.ndarray:
    """(T, V, 3) world positions of points fixed in bodies, over a trajectory's samples."""
    T = 1 if traj is None else traj.times.size
    out = np.empty((T, len(bodies), 3))
    for i, b in enumerate(bodies):
        bid = scene.body_id(b)
        if traj is not None and b in traj.positions:
            p = traj.positions[b]
        else:
            p = np.repeat(scene.body_pos0[bid][None], T, 0)
        if traj is not None and b in traj.quaternions:
            qs = traj.quaternions[b]
        else:
            qs = np.repeat(scene.body_quat0[bid][None], T, 0)
        if np.any(offsets[i]):
            R = np.stack([mtf.quaternion_matrix(qq)[:3, :3] for qq in qs])
            out[:, i] = p + R @ offsets[i]
        else:
            out[:, i] = p
    return out


def _focus_bounds(scene, trajectories, markers) -> np.ndarray:
    """Return the world AABB [m] to frame.

    That is what moves (over the whole animation), the markers, and the static geoms not much
    larger than those (so a table or a floor does not swamp the view).
    """
    m, d = scene.model, mujoco.MjData(scene.model)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_flex(m, d)
    moving = set(scene.moving_bodies())
    boxes, static = [], []
    for g in scene.geoms:
        if g.kind == "plane":
            continue
        c, r = d.geom_xpos[g.geom_id], float(m.geom_rbound[g.geom_id])
        (boxes if g.body in moving else static).append(np.stack([c - r, c + r]))
    for fl in scene.flexes:
        pts = _body_world_points(scene, None, fl.vertex_bodies, fl.vertex_offsets)[0]
        boxes.append(np.stack([pts.min(0) - fl.radius, pts.max(0) + fl.radius]))
    for tr in trajectories:
        for p in tr.positions.values():
            boxes.append(np.stack([p.min(0), p.max(0)]))
    for mk in markers:
        p = mk.points.reshape(-1, 3)
        p = p[np.isfinite(p).all(1)]
        if p.size:
            boxes.append(np.stack([p.min(0), p.max(0)]))
    if not boxes:
        return scene.bounds
    core = np.concatenate(boxes)
    size = float(np.max(core.max(0) - core.min(0)))
    boxes += [b for b in static if np.max(b[1] - b[0]) <= 2.0 * size]
    allp = np.concatenate(boxes)
    return np.stack([allp.min(0), allp.max(0)])


def _set_camera(vis: meshcat.Visualizer, bounds: np.ndarray, view: CameraView, aspect: float):
    """Centre the content on the orbit target (the world origin) and place the camera."""
    centre = np.asarray(view.target if view.target is not None else bounds.mean(0), dtype=float)
    vis[ROOT].set_transform(mtf.translation_matrix(-centre))
    radius = max(0.5 * float(np.linalg.norm(bounds[1] - bounds[0])), 0.05)
    fov = np.deg2rad(75.0)  # meshcat's default vertical field of view
    half = min(fov / 2, np.arctan(np.tan(fov / 2) * min(aspect, 1.0)))
    dist = view.distance if view.distance is not None else 0.9 * radius / np.sin(half)
    az, el = np.deg2rad(view.azimuth_deg), np.deg2rad(view.elevation_deg)
    off = dist * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    # The camera lives in "/Cameras/default/rotated", a frame turned so that y is up there.
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(off[0]), float(off[2]), float(-off[1])]
    )
    vis["/Cameras/default/rotated/<object>"].set_property("far", float(max(100.0, 20 * dist)))


def build_animation(
    vis: meshcat.Visualizer,
    scene: SceneModel,
    trajectories: Sequence[BodyTrajectory] = (),
    markers: Sequence[Marker] = (),
    *,
    ghost_opacity: float = 0.35,
    ghost_colors: Sequence[tuple[float, float, float] | None] | None = None,
    camera: CameraView | None = None,
    aspect: float = 1.6,
    fps: float = 30.0,
    max_rate: float = 60.0,
    repetitions: int = 1,
    grid: bool = False,
) -> Animation:
    """Draw a scene with its trajectories and markers into a visualizer and start the animation.

    The first trajectory moves the opaque scene (bodies it does not mention stay at their
    initial pose); each further trajectory is drawn as a translucent ghost copy of the bodies it
    mentions (``scene/ghosts/<name>/bodies/<body>``). Flex edges are tubes that follow their
    vertex bodies. Paths: ``/meshcat/scene/bodies/<body>/<geom>``,
    ``/meshcat/scene/flex/<flex>/seg<i>``, ``/meshcat/scene/markers/<marker>/...``.

    Args:
        vis: Visualizer (e.g. from :func:`toolkit.viz.session.meshcat_session`).
        scene: The scene.
        trajectories: Rollout first, then ghosts (e.g. the plan). May be empty (static scene).
        markers: Points / polylines.
        ghost_opacity: Opacity of ghost copies in [0, 1].
        ghost_colors: Optional RGB override per ghost (None keeps the model's colours).
        camera: Camera placement (default: framing what moves).
        aspect: Expected width/height of the view (for framing).
        fps: Frame rate of the animation clips (keys are at exact times) [1/s].
        max_rate: At most this many samples per second of trajectory are kept [1/s].
        repetitions: How many times the animation plays.
        grid: Show meshcat's grid and axes.

    Returns:
        The meshcat Animation that was sent.
    """
    names = [t.name for t in trajectories]
    if len(set(names)) != len(names):
        raise DataError(f"trajectory names must be unique, got {names}")
    if len({m.name for m in markers}) != len(markers):
        raise DataError("marker names must be unique")
    if not 0.0 <= ghost_opacity <= 1.0:
        raise DataError(f"ghost_opacity must be in [0, 1], got {ghost_opacity}")
    known = set(scene.body_names)
    for tr in trajectories:
        unknown = sorted((set(tr.positions) | set(tr.quaternions)) - known)
        if unknown:
            raise FrameError(
                f"trajectory {tr.name!r} names bodies not in the scene: {unknown[:8]} "
                f"(scene bodies: {list(scene.body_names[:12])}...)"
            )
    starts = [t.times[0] for t in trajectories] + [
        m.times[0] for m in markers if m.times is not None
    ]
    t0 = min(starts) if starts else 0.0
    anim = Animation(default_framerate=fps)
    root = vis[ROOT]
    moving = set(scene.moving_bodies())

    for i, tr in enumerate(trajectories):
        ghost = i > 0
        base = root["ghosts"][tr.name] if ghost else root
        color = None
        if ghost and ghost_colors is not None and i - 1 < len(ghost_colors):
            color = ghost_colors[i - 1]
        opacity = ghost_opacity if ghost else 1.0
        mentioned = (set(tr.positions) | set(tr.quaternions)) & moving
        draw_scene(
            base,
            scene,
            bodies=None if not ghost else tuple(mentioned),
            opacity=opacity,
            color=color,
        )
        idx = _sample(tr.times, max_rate)
        frames = (tr.times[idx] - t0) * fps
        for b in sorted(mentioned):
            bid = scene.body_id(b)
            p = tr.positions.get(b, np.repeat(scene.body_pos0[bid][None], tr.times.size, 0))
            q = tr.quaternions.get(b, np.repeat(scene.body_quat0[bid][None], tr.times.size, 0))
            tracks = {
                "position": ("vector3", frames, p[idx].tolist()),
                "quaternion": ("quaternion", frames, np.roll(q[idx], -1, axis=1).tolist()),
            }
            anim.clips[base["bodies"][b].path] = _clip(tracks, fps)
        for fl in scene.flexes:
            if ghost and not (set(fl.vertex_bodies) & mentioned):
                continue
            sub = _StaticOrTraj(tr, idx) if set(fl.vertex_bodies) & mentioned else None
            _draw_flex(base["flex"][fl.name], anim, scene, fl, sub, frames, opacity, color, fps)
    if not trajectories:
        draw_scene(root, scene)
        for fl in scene.flexes:
            _draw_flex(root["flex"][fl.name], anim, scene, fl, None, None, 1.0, None, fps)

    for mk in markers:
        node = root["markers"][mk.name]
        mat_args = (np.r_[mk.color, 1.0], mk.opacity)
        if mk.times is None:
            frames = None
            pts = mk.points
        else:
            idx = _sample(mk.times, max_rate)
            frames = (mk.times[idx] - t0) * fps
            pts = mk.points[idx]
        if mk.kind == "line":
            a, b = pts[:, :-1], pts[:, 1:]
            if mk.closed:
                a, b = pts, np.roll(pts, -1, axis=1)
            _draw_tubes(node, anim, a, b, frames, mk.radius, mat_args, fps)
        else:
            _draw_points(node, anim, pts, frames, mk.radius, mat_args, fps)

    _set_camera(vis, _focus_bounds(scene, trajectories, markers), camera or CameraView(), aspect)
    vis["/Grid"].set_property("visible", bool(grid))
    vis["/Axes"].set_property("visible", bool(grid))
    if anim.clips:
        vis.set_animation(anim, play=True, repetitions=int(repetitions))
    return anim


class _StaticOrTraj:
    """A trajectory restricted to the kept sample indices."""

    def __init__(self, traj: BodyTrajectory, idx: np.ndarray):
        self.times = traj.times[idx]
        self.positions = {b: p[idx] for b, p in traj.positions.items()}
        self.quaternions = {b: q[idx] for b, q in traj.quaternions.items()}


def _draw_flex(vis, anim, scene, fl, traj, frames, opacity, color, fps) -> None:
    pts = _body_world_points(scene, traj, fl.vertex_bodies, fl.vertex_offsets)
    a, b = pts[:, fl.edges[:, 0]], pts[:, fl.edges[:, 1]]
    rgba = fl.rgba if color is None else np.r_[color, fl.rgba[3]]
    _draw_tubes(vis, anim, a, b, None if traj is None else frames, fl.radius, (rgba, opacity), fps)


def _draw_points(vis, anim, pts, frames, radius, mat_args, fps) -> None:
    hidden = ~np.isfinite(pts).all(-1)
    for k in range(pts.shape[1]):
        # meshcat's static HTML replays the animation before the objects, and set_object
        # replaces a node's three.js object: animate a group and hang the shape below it.
        node = vis[f"p{k}"]
        node["sphere"].set_object(mg.Sphere(radius), material(*mat_args))
        p = _fill_hidden(pts[:, k], hidden[:, k])
        node.set_transform(mtf.translation_matrix(p[0]))
        if frames is None:
            if hidden[0, k]:
                node.set_property("visible", False)
            continue
        tracks = {"position": ("vector3", frames, p.tolist())}
        if hidden[:, k].any():
            tracks["visible"] = ("boolean", frames, [bool(v) for v in ~hidden[:, k]])
        anim.clips[node.path] = _clip(tracks, fps)


def write_animation_html(
    path: str | os.PathLike,
    scene: SceneModel | str | os.PathLike,
    trajectories: BodyTrajectory | Sequence[BodyTrajectory] = (),
    markers: Sequence[Marker] = (),
    *,
    timeout_s: float = 60.0,
    **options,
) -> Path:
    """Animate trajectories of a scene and write one self-contained HTML file (atomically).

    A private headless meshcat server is started and always shut down; the HTML is meshcat's
    ``Visualizer.static_html()`` (viewer code and scene inline, works offline).

    Args:
        path: Destination ``.html`` file.
        scene: A :class:`SceneModel`, or an MJCF path / XML text to load one from.
        trajectories: One trajectory, or rollout first then ghosts (see :func:`build_animation`).
        markers: Points / polylines to draw.
        timeout_s: Time-out for the meshcat server [s].
        **options: Passed to :func:`build_animation` (ghost_opacity, camera, fps, ...).

    Returns:
        The HTML path.
    """
    if not isinstance(scene, SceneModel):
        scene = load_scene(scene)
    if isinstance(trajectories, BodyTrajectory):
        trajectories = [trajectories]
    with meshcat_session(timeout_s) as vis:
        build_animation(vis, scene, list(trajectories), list(markers), **options)
        html = static_html(vis)
    return atomic_write_bytes(path, html.encode("utf-8"))


def ghost_color(i: int) -> tuple[float, float, float]:
    """Return a distinct RGB colour for the i-th ghost copy."""
    palette = [(0.15, 0.45, 0.95), (0.1, 0.75, 0.3), (0.95, 0.6, 0.1), (0.7, 0.3, 0.85)]
    return palette[i % len(palette)]
