"""A meshcat scene built from MuJoCo's compiled model of an MJCF: every geom, flex and colour."""

from __future__ import annotations

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
import trimesh

from toolkit.errors import ModelError
from toolkit.viz.common import rgb_to_int
from toolkit.viz.scene_model import FlexSpec, GeomSpec, SceneModel, load_scene

__all__ = [
    "FlexSpec",
    "GeomSpec",
    "SceneModel",
    "draw_scene",
    "geom_geometry",
    "load_scene",
    "material",
    "pose_matrix",
]

_PLANE_THICKNESS = 1e-3  # [m] planes are drawn as thin boxes whose top face is the plane


def pose_matrix(pos: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    """Return the 4x4 transform of a position [m] and a (w, x, y, z) quaternion."""
    q = np.asarray(quat_wxyz, dtype=float)
    T = mtf.quaternion_matrix(q / np.linalg.norm(q))
    T[:3, 3] = pos
    return T


class _ZCylinder(mg.Cylinder):
    """A meshcat (three.js, y-axis) cylinder turned to MuJoCo's z-axis convention."""

    def intrinsic_transform(self) -> np.ndarray:
        # meshcat flattens this row-major while three.js reads column-major: hand it the
        # transpose so the viewer applies Rx(+90 deg) (three.js y -> MuJoCo z).
        return mtf.rotation_matrix(np.pi / 2, [1, 0, 0]).T


def geom_geometry(geom: GeomSpec, plane_half_extent: float = 1.0) -> tuple[mg.Geometry, np.ndarray]:
    """Return the meshcat geometry of a geom and an extra transform in the geom frame.

    Args:
        geom: The geom.
        plane_half_extent: Half size used for infinite planes [m].

    Returns:
        (geometry, 4x4 transform applied after the geom's own pose).
    """
    s, eye = geom.size, np.eye(4)
    if geom.kind == "box":
        return mg.Box(list(2 * s[:3])), eye
    if geom.kind == "sphere":
        return mg.Sphere(float(s[0])), eye
    if geom.kind == "ellipsoid":
        return mg.Ellipsoid(list(s[:3])), eye
    if geom.kind == "cylinder":
        return _ZCylinder(float(2 * s[1]), float(s[0])), eye
    if geom.kind == "capsule":
        mesh = trimesh.creation.capsule(height=float(2 * s[1]), radius=float(s[0]), count=[24, 24])
        return mg.TriangularMeshGeometry(mesh.vertices, mesh.faces), eye
    if geom.kind == "plane":
        hx = s[0] if s[0] > 0 else plane_half_extent
        hy = s[1] if s[1] > 0 else plane_half_extent
        return mg.Box([2 * hx, 2 * hy, _PLANE_THICKNESS]), mtf.translation_matrix(
            [0, 0, -_PLANE_THICKNESS / 2]
        )
    if geom.kind in ("mesh", "hfield"):
        return mg.TriangularMeshGeometry(geom.vertices, geom.faces), eye
    raise ModelError(f"geom {geom.name}: cannot draw kind {geom.kind!r}")


def material(rgba: np.ndarray, opacity: float = 1.0, color: np.ndarray | None = None):
    """Make a Phong material of an RGBA colour scaled by ``opacity`` (``color``: RGB override)."""
    rgb = rgba[:3] if color is None else np.asarray(color, dtype=float)
    alpha = float(np.clip(rgba[3] * opacity, 0.0, 1.0))
    return mg.MeshPhongMaterial(
        color=rgb_to_int(rgb),
        opacity=alpha,
        transparent=alpha < 1.0,
        depthWrite=alpha >= 1.0,
    )


def draw_scene(
    vis: meshcat.Visualizer,
    scene: SceneModel,
    *,
    bodies: tuple[str, ...] | None = None,
    opacity: float = 1.0,
    color: np.ndarray | None = None,
    plane_half_extent: float | None = None,
) -> dict[str, str]:
    """Draw the scene's geoms and flex vertices under ``vis``, bodies at their initial poses.

    The tree is ``vis/bodies/<body>/<geom>``: body nodes carry the body's world pose (that is
    what an animation moves), geom nodes their fixed pose in the body frame. Flex edges are not
    drawn here (see :func:`toolkit.viz.tracks.draw_tubes`).

    Args:
        vis: Visualizer (sub)path to draw under.
        scene: The scene.
        bodies: Only these bodies (default: all, the world body included).
        opacity: Opacity factor (e.g. 0.35 for a ghost copy).
        color: RGB override for every geom (default: the model's colours).
        plane_half_extent: Half size of infinite planes [m] (default: from the scene bounds).

    Returns:
        Map body name → meshcat path of its node, for every body node drawn.
    """
    if plane_half_extent is None:
        span = np.max(scene.bounds[1] - scene.bounds[0])
        centre = np.abs(scene.bounds).max()
        plane_half_extent = float(max(1.0, 1.5 * span, centre + span))
    wanted = set(scene.body_names if bodies is None else bodies)
    nodes: dict[str, str] = {}
    for g in scene.geoms:
        if g.body not in wanted:
            continue
        node = vis["bodies"][g.body]
        geometry, extra = geom_geometry(g, plane_half_extent)
        node[g.name].set_object(geometry, material(g.rgba, opacity, color))
        node[g.name].set_transform(pose_matrix(g.pos, g.quat) @ extra)
        nodes[g.body] = node.path.lower()
    for fl in scene.flexes:
        for i, b in enumerate(fl.vertex_bodies):
            if b not in wanted:
                continue
            node = vis["bodies"][b][f"{fl.name}_vertex"]
            node.set_object(mg.Sphere(fl.radius), material(fl.rgba, opacity, color))
            node.set_transform(mtf.translation_matrix(fl.vertex_offsets[i]))
            nodes[b] = vis["bodies"][b].path.lower()
    for b in nodes:
        bid = scene.body_id(b)
        vis["bodies"][b].set_transform(pose_matrix(scene.body_pos0[bid], scene.body_quat0[bid]))
    return nodes
