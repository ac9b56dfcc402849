"""Animated meshcat playback of body trajectories (rollout + translucent plan ghosts) to HTML."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import meshcat
import numpy as np
from meshcat.animation import Animation

from toolkit.errors import DataError, FrameError
from toolkit.viz.camera import CameraView, focus_bounds, set_camera
from toolkit.viz.common import ROOT, atomic_write_bytes
from toolkit.viz.scene import SceneModel, draw_scene, load_scene
from toolkit.viz.session import meshcat_session, static_html
from toolkit.viz.tracks import (
    SampledTrajectory,
    clip,
    draw_flex,
    draw_points,
    draw_tubes,
    sample,
)
from toolkit.viz.trajectory import BodyTrajectory, Marker

__all__ = [
    "BodyTrajectory",
    "CameraView",
    "Marker",
    "build_animation",
    "ghost_color",
    "with_legend",
    "write_animation_html",
]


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
    _check_inputs(scene, trajectories, markers, ghost_opacity)
    starts = [t.times[0] for t in trajectories] + [
        m.times[0] for m in markers if m.times is not None
    ]
    t0 = min(starts) if starts else 0.0
    anim = Animation(default_framerate=fps)
    root = vis[ROOT]
    for i, tr in enumerate(trajectories):
        color = None
        if i > 0 and ghost_colors is not None and i - 1 < len(ghost_colors):
            color = ghost_colors[i - 1]
        opacity = ghost_opacity if i > 0 else 1.0
        _animate_trajectory(root, anim, scene, tr, i > 0, opacity, color, t0, fps, max_rate)
    if not trajectories:
        draw_scene(root, scene)
        for fl in scene.flexes:
            draw_flex(root["flex"][fl.name], anim, scene, fl, None, None, 1.0, None, fps)
    for mk in markers:
        _draw_marker(root["markers"][mk.name], anim, mk, t0, fps, max_rate)
    set_camera(vis, focus_bounds(scene, trajectories, markers), camera or CameraView(), aspect)
    vis["/Grid"].set_property("visible", bool(grid))
    vis["/Axes"].set_property("visible", bool(grid))
    if anim.clips:
        vis.set_animation(anim, play=True, repetitions=int(repetitions))
    return anim


def _check_inputs(scene: SceneModel, trajectories, markers, ghost_opacity: float) -> None:
    """Refuse duplicate names, a bad opacity and bodies the scene does not have."""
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


def _animate_trajectory(
    root, anim: Animation, scene: SceneModel, tr: BodyTrajectory, ghost: bool,
    opacity: float, color, t0: float, fps: float, max_rate: float,
) -> None:  # fmt: skip
    """Draw the scene (or a ghost copy of the bodies ``tr`` names) and add its clips."""
    base = root["ghosts"][tr.name] if ghost else root
    mentioned = (set(tr.positions) | set(tr.quaternions)) & set(scene.moving_bodies())
    draw_scene(
        base,
        scene,
        bodies=None if not ghost else tuple(mentioned),
        opacity=opacity,
        color=color,
    )
    idx = sample(tr.times, max_rate)
    frames = (tr.times[idx] - t0) * fps
    for b in sorted(mentioned):
        bid = scene.body_id(b)
        p = tr.positions.get(b, np.repeat(scene.body_pos0[bid][None], tr.times.size, 0))
        q = tr.quaternions.get(b, np.repeat(scene.body_quat0[bid][None], tr.times.size, 0))
        tracks = {
            "position": ("vector3", frames, p[idx].tolist()),
            "quaternion": ("quaternion", frames, np.roll(q[idx], -1, axis=1).tolist()),
        }
        anim.clips[base["bodies"][b].path] = clip(tracks, fps)
    for fl in scene.flexes:
        if ghost and not (set(fl.vertex_bodies) & mentioned):
            continue
        sub = SampledTrajectory(tr, idx) if set(fl.vertex_bodies) & mentioned else None
        draw_flex(base["flex"][fl.name], anim, scene, fl, sub, frames, opacity, color, fps)


def _draw_marker(node, anim: Animation, mk: Marker, t0: float, fps: float, max_rate: float):
    """Spheres or tubes of one marker, animated when it has times."""
    mat_args = (np.r_[mk.color, 1.0], mk.opacity)
    if mk.times is None:
        frames = None
        pts = mk.points
    else:
        idx = sample(mk.times, max_rate)
        frames = (mk.times[idx] - t0) * fps
        pts = mk.points[idx]
    if mk.kind == "line":
        a, b = pts[:, :-1], pts[:, 1:]
        if mk.closed:
            a, b = pts, np.roll(pts, -1, axis=1)
        draw_tubes(node, anim, a, b, frames, mk.radius, mat_args, fps)
    else:
        draw_points(node, anim, pts, frames, mk.radius, mat_args, fps)


def write_animation_html(
    path: str | os.PathLike,
    scene: SceneModel | str | os.PathLike,
    trajectories: BodyTrajectory | Sequence[BodyTrajectory] = (),
    markers: Sequence[Marker] = (),
    *,
    timeout_s: float = 60.0,
    legend: Sequence[tuple[str, tuple[float, float, float]]] = (),
    title: str | None = None,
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
        legend: (label, RGB in [0, 1]) rows of a key drawn over the view's top-left corner,
            e.g. what the opaque scene and each ghost show.
        title: A heading above the legend.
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
    if legend or title:
        html = with_legend(html, legend, title)
    return atomic_write_bytes(path, html.encode("utf-8"))


def with_legend(
    html: str, legend: Sequence[tuple[str, tuple[float, float, float]]], title: str | None = None
) -> str:
    """Insert a fixed key (title and coloured rows) over the viewer of a static HTML page."""
    from html import escape

    rows = "".join(
        f'<div><span style="display:inline-block;width:0.9em;height:0.9em;margin-right:0.4em;'
        f"background:rgb({','.join(str(int(round(255 * c))) for c in rgb)});"
        f'vertical-align:middle"></span>{escape(label)}</div>'
        for label, rgb in legend
    )
    head = f'<div style="font-weight:bold">{escape(title)}</div>' if title else ""
    div = (
        '<div id="legend" style="position:fixed;top:8px;left:8px;z-index:10;padding:6px 10px;'
        "background:rgba(255,255,255,0.85);border-radius:4px;font:13px sans-serif;"
        f'color:#222;pointer-events:none">{head}{rows}</div>'
    )
    if "</body>" in html:
        return html.replace("</body>", div + "</body>", 1)
    return html + div


def ghost_color(i: int) -> tuple[float, float, float]:
    """Return a distinct RGB colour for the i-th ghost copy."""
    palette = [(0.15, 0.45, 0.95), (0.1, 0.75, 0.3), (0.95, 0.6, 0.1), (0.7, 0.3, 0.85)]
    return palette[i % len(palette)]
