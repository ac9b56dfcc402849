"""Meshcat animation tracks: sampled body poses, tubes between moving points, spheres."""

from __future__ import annotations

from collections.abc import Sequence

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
from meshcat.animation import Animation, AnimationClip, AnimationTrack

from toolkit.viz.scene import FlexSpec, SceneModel, material
from toolkit.viz.trajectory import BodyTrajectory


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


def clip(tracks: dict[str, tuple[str, np.ndarray, list]], fps: float) -> AnimationClip:
    """An animation clip from ``{property: (three.js type, frames, values)}``."""
    out = AnimationClip(fps=fps)
    for prop, (jstype, frames, values) in tracks.items():
        out.tracks[prop] = AnimationTrack(prop, jstype, list(map(float, frames)), values)
    return out


def sample(times: np.ndarray, max_rate: float) -> np.ndarray:
    """Pick sample indices at most ``max_rate`` per second apart, always keeping the last."""
    keep, last = [0], times[0]
    for k in range(1, len(times)):
        if times[k] - last >= 1.0 / max_rate - 1e-12:
            keep.append(k)
            last = times[k]
    if keep[-1] != len(times) - 1:
        keep.append(len(times) - 1)
    return np.array(keep)


def draw_tubes(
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
        node = vis[f"{prefix}{e}"]  # animated group; the shape is a child (see draw_points)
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
        m_ = fill_hidden(mid[:, e], hidden[:, e])
        q_ = fill_hidden(q[:, e], hidden[:, e])
        s_ = fill_hidden(scale[:, e], hidden[:, e])
        tracks = {
            "position": ("vector3", frames, m_.tolist()),
            "quaternion": ("quaternion", frames, q_.tolist()),
            "scale": ("vector3", frames, s_.tolist()),
        }
        if hidden[:, e].any():
            tracks["visible"] = ("boolean", frames, [bool(v) for v in ~hidden[:, e]])
        anim.clips[node.path] = clip(tracks, fps)


def fill_hidden(x: np.ndarray, hidden: np.ndarray) -> np.ndarray:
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


def body_world_points(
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


class SampledTrajectory:
    """A body trajectory restricted to the kept sample indices (see :func:`sample`)."""

    def __init__(self, traj: BodyTrajectory, idx: np.ndarray):
        self.times = traj.times[idx]
        self.positions = {b: p[idx] for b, p in traj.positions.items()}
        self.quaternions = {b: q[idx] for b, q in traj.quaternions.items()}


def draw_flex(
    vis: meshcat.Visualizer,
    anim: Animation,
    scene: SceneModel,
    fl: FlexSpec,
    traj: SampledTrajectory | None,
    frames: np.ndarray | None,
    opacity: float,
    color: Sequence[float] | None,
    fps: float,
) -> None:
    """Tubes along the edges of a flex, following its vertex bodies (static when no traj)."""
    pts = body_world_points(scene, traj, fl.vertex_bodies, fl.vertex_offsets)
    a, b = pts[:, fl.edges[:, 0]], pts[:, fl.edges[:, 1]]
    rgba = fl.rgba if color is None else np.r_[color, fl.rgba[3]]
    draw_tubes(vis, anim, a, b, None if traj is None else frames, fl.radius, (rgba, opacity), fps)


def draw_points(
    vis: meshcat.Visualizer,
    anim: Animation,
    pts: np.ndarray,
    frames: np.ndarray | None,
    radius: float,
    mat_args: tuple,
    fps: float,
) -> None:
    """Spheres at points (T, K, 3), animated over ``frames`` (NaN hides a point)."""
    hidden = ~np.isfinite(pts).all(-1)
    for k in range(pts.shape[1]):
        # meshcat's static HTML replays the animation before the objects, and set_object
        # replaces a node's three.js object: animate a group and hang the shape below it.
        node = vis[f"p{k}"]
        node["sphere"].set_object(mg.Sphere(radius), material(*mat_args))
        p = fill_hidden(pts[:, k], hidden[:, k])
        node.set_transform(mtf.translation_matrix(p[0]))
        if frames is None:
            if hidden[0, k]:
                node.set_property("visible", False)
            continue
        tracks = {"position": ("vector3", frames, p.tolist())}
        if hidden[:, k].any():
            tracks["visible"] = ("boolean", frames, [bool(v) for v in ~hidden[:, k]])
        anim.clips[node.path] = clip(tracks, fps)
