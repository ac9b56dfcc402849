"""Camera placement for meshcat playback: framing what moves, orbit target at the origin."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import meshcat
import meshcat.transformations as mtf
import mujoco
import numpy as np

from toolkit.viz.common import ROOT
from toolkit.viz.scene_model import SceneModel
from toolkit.viz.tracks import body_world_points
from toolkit.viz.trajectory import BodyTrajectory, Marker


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


def focus_bounds(
    scene: SceneModel, trajectories: Sequence[BodyTrajectory], markers: Sequence[Marker]
) -> np.ndarray:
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
        pts = body_world_points(scene, None, fl.vertex_bodies, fl.vertex_offsets)[0]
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


def set_camera(
    vis: meshcat.Visualizer, bounds: np.ndarray, view: CameraView, aspect: float
) -> None:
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
