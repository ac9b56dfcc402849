"""Coal collision shapes, fixed obstacles and moving collision bodies (with casadi poses)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import casadi as ca
import coal
import numpy as np
import trimesh

from toolkit.errors import GeometryError

PoseFn = Callable[[ca.SX | ca.MX | np.ndarray], tuple]
"""q -> (p, R): position (3,) [m] and rotation (3, 3) of a body, casadi or numpy."""

TALL = 2.0
"""Default height [m] of planar obstacles extruded along z (tall, so normals stay in-plane)."""


def _positive(value, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{what} must be a number, got {value!r}") from exc
    if not np.isfinite(v) or v <= 0.0:
        raise GeometryError(f"{what} must be finite and > 0, got {v}")
    return v


def as_points(vertices, dim: int | Sequence[int], what: str = "vertices") -> np.ndarray:
    """Validate a vertex array of shape (m, dim) with finite entries and return it as floats.

    Args:
        vertices: array-like of shape (m, dim).
        dim: accepted column count(s), e.g. 3 or (2, 3).
        what: name used in error messages.

    Raises:
        GeometryError: wrong shape, too few points or non-finite values.
    """
    dims = (dim,) if isinstance(dim, int) else tuple(dim)
    try:
        v = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{what}: not a numeric array") from exc
    if v.ndim != 2 or v.shape[1] not in dims:
        want = "|".join(map(str, dims))
        raise GeometryError(f"{what}: expected shape (m, {want}), got {v.shape}")
    if v.shape[0] < v.shape[1] + 1:
        raise GeometryError(f"{what}: need at least {v.shape[1] + 1} points, got {v.shape[0]}")
    if not np.all(np.isfinite(v)):
        raise GeometryError(f"{what}: non-finite entries")
    return v


def box(size) -> coal.Box:
    """Box from full side lengths ``(lx, ly, lz)`` [m] (MJCF gives half sizes: pass 2x)."""
    s = np.asarray(size, dtype=float).ravel()
    if s.size != 3:
        raise GeometryError(f"box size must have 3 entries (full lengths [m]), got {s.size}")
    lx, ly, lz = (_positive(x, f"box size[{i}]") for i, x in enumerate(s))
    return coal.Box(lx, ly, lz)


def sphere(radius) -> coal.Sphere:
    """Sphere of radius [m]."""
    return coal.Sphere(_positive(radius, "sphere radius"))


def capsule(radius, length) -> coal.Capsule:
    """Capsule along local z: radius [m] and full length of its core segment [m]."""
    return coal.Capsule(_positive(radius, "capsule radius"), _positive(length, "capsule length"))


def cylinder(radius, length) -> coal.Cylinder:
    """Cylinder along local z: radius [m] and full length [m]."""
    return coal.Cylinder(_positive(radius, "cylinder radius"), _positive(length, "cylinder length"))


def _convex_from_mesh(mesh: trimesh.Trimesh) -> coal.Convex:
    pts = coal.StdVec_Vec3s()
    for p in np.asarray(mesh.vertices, dtype=float):
        pts.append(p)
    tris = coal.StdVec_Triangle()
    for a, b, c in np.asarray(mesh.faces, dtype=int):
        tris.append(coal.Triangle(int(a), int(b), int(c)))
    return coal.Convex(pts, tris)


def convex_hull(vertices) -> coal.Convex:
    """Convex polytope (Coal ``Convex``) as the convex hull of 3D points, through trimesh.

    Args:
        vertices: (m, 3) points [m], m >= 4, not all in one plane.

    Raises:
        GeometryError: wrong array shape, non-finite values, or a degenerate (flat) hull.
    """
    v = as_points(vertices, 3)
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            hull = trimesh.convex.convex_hull(v)
            volume = float(hull.volume)
    except Exception as exc:  # qhull raises on coplanar / degenerate input
        raise GeometryError(f"convex hull of {len(v)} points failed (degenerate?): {exc}") from exc
    if not volume > 1e-15 or len(hull.faces) < 4:
        raise GeometryError(f"convex hull of {len(v)} points is flat (volume {volume:.3g})")
    return _convex_from_mesh(hull)


def convex_mesh(mesh: trimesh.Trimesh, require_convex: bool = True) -> coal.Convex:
    """Coal ``Convex`` from a trimesh mesh.

    Args:
        mesh: a watertight mesh [m].
        require_convex: when True a non-convex mesh raises; when False its hull is used.

    Raises:
        GeometryError: not a mesh, empty, or non-convex while ``require_convex``.
    """
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise GeometryError(f"convex_mesh expects a non-empty trimesh.Trimesh, got {type(mesh)}")
    if require_convex and not mesh.is_convex:
        raise GeometryError(
            "mesh is not convex; pass require_convex=False to use its convex hull instead"
        )
    return convex_hull(mesh.vertices)


def prism(polygon_xy, height: float = TALL, z_center: float = 0.0) -> coal.Convex:
    """Convex prism over a planar polygon, extruded along z (for planar problems).

    Args:
        polygon_xy: (m, 2) polygon vertices [m] in the obstacle frame (any order).
        height: extrusion height [m]; keep it large so penetration normals stay in-plane.
        z_center: centre of the extrusion along z [m].
    """
    p = as_points(polygon_xy, 2, "polygon")
    h = _positive(height, "prism height")
    lo = np.c_[p, np.full(len(p), z_center - h / 2)]
    hi = np.c_[p, np.full(len(p), z_center + h / 2)]
    return convex_hull(np.vstack([lo, hi]))


def shape_vertices(shape) -> np.ndarray:
    """Vertices (m, 3) [m] of a Box or Convex shape in its own frame (for polytope separation)."""
    if isinstance(shape, coal.Box):
        h = np.asarray(shape.halfSide, dtype=float)
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return signs * h
    if isinstance(shape, coal.ConvexBase):
        return np.asarray(shape.points(), dtype=float).copy()
    raise GeometryError(f"shape {type(shape).__name__} has no vertices (use a Box or Convex)")


def mesh_to_convex(bvh) -> coal.Convex:
    """Convex hull of a Coal BVH mesh (as loaded by Pinocchio) through trimesh."""
    v = np.asarray(bvh.vertices(), dtype=float)
    if v.ndim != 2 or len(v) < 4:
        raise GeometryError(f"mesh has {len(v)} vertices; cannot build a convex hull")
    return convex_hull(v)


def _rotation(R) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise GeometryError(f"rotation must be a finite 3x3 matrix, got shape {R.shape}")
    if np.linalg.norm(R.T @ R - np.eye(3)) > 1e-6 or np.linalg.det(R) < 0:
        raise GeometryError("rotation is not a proper rotation matrix (R^T R != I or det < 0)")
    return R


def rot_z(theta: float) -> np.ndarray:
    """Rotation matrix about z by ``theta`` [rad]."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class Obstacle:
    """A fixed obstacle: a Coal shape at a world pose.

    Attributes:
        name: obstacle name (used in reports).
        shape: Coal collision geometry.
        position: (3,) world position of the shape frame [m].
        rotation: (3, 3) world rotation of the shape frame.
    """

    name: str
    shape: coal.CollisionGeometry
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self):
        if not isinstance(self.shape, coal.CollisionGeometry):
            raise GeometryError(f"obstacle '{self.name}': shape is not a Coal geometry")
        p = np.asarray(self.position, dtype=float).ravel()
        if p.size != 3 or not np.all(np.isfinite(p)):
            raise GeometryError(f"obstacle '{self.name}': position must be 3 finite numbers")
        self.position = p
        self.rotation = _rotation(self.rotation)

    def transform(self) -> coal.Transform3s:
        """World pose as a Coal transform."""
        return coal.Transform3s(self.rotation, self.position)

    def vertices(self) -> np.ndarray:
        """World vertices (m, 3) [m] of a Box/Convex obstacle."""
        return shape_vertices(self.shape) @ self.rotation.T + self.position

    def planar_footprint(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Footprint of an upright box obstacle (as :meth:`planar_box` makes it).

        Returns:
            Centre (2,) [m], half sizes (2,) [m] and yaw about z [rad].

        Raises:
            GeometryError: If the shape is not a box or its z axis is not vertical.
        """
        if not isinstance(self.shape, coal.Box):
            raise GeometryError(f"obstacle '{self.name}': footprint needs a box shape")
        R = self.rotation
        if abs(R[2, 2] - 1.0) > 1e-9:
            raise GeometryError(f"obstacle '{self.name}': box is not upright (z axis tilted)")
        half = np.asarray(self.shape.halfSide, dtype=float)[:2].copy()
        return self.position[:2].copy(), half, float(np.arctan2(R[1, 0], R[0, 0]))

    @classmethod
    def planar_box(cls, name, center_xy, size_xy, yaw: float = 0.0, height: float = TALL):
        """Rectangle in the plane, tall in z: centre (2,) [m], full sizes (2,) [m], yaw [rad]."""
        c = np.asarray(center_xy, dtype=float).ravel()
        s = np.asarray(size_xy, dtype=float).ravel()
        if c.size != 2 or s.size != 2:
            raise GeometryError(f"planar box '{name}': centre and size need 2 entries each")
        return cls(name, box([s[0], s[1], height]), np.r_[c, 0.0], rot_z(yaw))

    @classmethod
    def planar_polygon(cls, name, polygon_xy, height: float = TALL):
        """Convex polygon (m, 2) [m] in world coordinates, extruded along z."""
        return cls(name, prism(polygon_xy, height))


@dataclass
class CollisionBody:
    """A moving collision body: a Coal shape whose pose is a function of the configuration q.

    Attributes:
        name: body name (used in reports).
        shape: Coal collision geometry.
        pose: callable q -> (p, R) accepting casadi symbols (and numpy arrays) [m].
        nq: size of q.
    """

    name: str
    shape: coal.CollisionGeometry
    pose: PoseFn
    nq: int
    _fn: ca.Function | None = field(default=None, repr=False)

    def __post_init__(self):
        if not isinstance(self.shape, coal.CollisionGeometry):
            raise GeometryError(f"body '{self.name}': shape is not a Coal geometry")
        if not callable(self.pose):
            raise GeometryError(f"body '{self.name}': pose must be a callable q -> (p, R)")
        if int(self.nq) < 0:
            raise GeometryError(f"body '{self.name}': nq must be >= 0")

    def pose_function(self) -> ca.Function:
        """Return the casadi Function q -> (p (3x1), R (3x3)), built once."""
        if self._fn is None:
            q = ca.SX.sym("q", int(self.nq))
            p, R = self.pose(q)
            p, R = ca.reshape(ca.SX(p), 3, 1), ca.SX(R)
            if R.shape != (3, 3):
                raise GeometryError(f"body '{self.name}': pose(q) must return p (3,), R (3, 3)")
            # cse: position and rotation share the kinematics (a robot frame's placement)
            self._fn = ca.Function(f"pose_{self.name}", [q], [p, R], {"cse": True})
        return self._fn

    def pose_numeric(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Numeric pose (p (3,), R (3, 3)) at configuration q."""
        p, R = self.pose_function()(np.asarray(q, dtype=float).ravel())
        return np.asarray(p).ravel(), np.asarray(R)

    @classmethod
    def planar_point(cls, name, shape, xy_index=(0, 1), theta_index: int | None = None, nq=2):
        """Body moving in the plane: x, y (and optionally yaw) read from entries of q."""
        ix, iy = xy_index

        def pose(q):
            p = ca.vertcat(q[ix], q[iy], 0)
            if theta_index is None:
                return p, ca.DM.eye(3)
            c, s = ca.cos(q[theta_index]), ca.sin(q[theta_index])
            return p, ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))

        return cls(name, shape, pose, nq)


def _coal_shape(geometry) -> coal.CollisionGeometry:
    if isinstance(geometry, coal.BVHModelBase):
        return mesh_to_convex(geometry)
    if isinstance(geometry, coal.CollisionGeometry):
        return geometry
    raise GeometryError(f"unsupported collision geometry {type(geometry).__name__}")


def bodies_from_robot(robot, names: Sequence[str] | None = None) -> list[CollisionBody]:
    """Collision bodies from ``robot.collision_model`` (Pinocchio GeometryModel).

    For a robot from ``Robot.from_mjcf`` the collision model holds every MuJoCo geom with
    nonzero contype or conaffinity, named as in MuJoCo (unnamed: ``<body>_geom<k>``): spheres,
    capsules, cylinders, boxes, ellipsoids, planes (half-spaces z <= 0) and meshes as their
    convex hulls, as MuJoCo collides them; world geoms get constant poses.

    Each geometry's pose is its parent frame's placement (``robot.frame_position`` /
    ``robot.frame_rotation``, casadi in q) composed with the geometry's placement relative to
    that frame. Meshes become their convex hulls (through trimesh).

    Args:
        robot: a ``toolkit.robot.model.Robot`` (needs ``model``, ``collision_model``, ``nq``,
            ``frame_position(name, q)``, ``frame_rotation(name, q)``).
        names: geometry names to keep (default: all).

    Raises:
        GeometryError: an unknown geometry name or an unsupported geometry type.
    """
    gmodel, model = robot.collision_model, robot.model
    objs = {o.name: o for o in gmodel.geometryObjects}
    wanted = list(objs) if names is None else list(names)
    missing = [n for n in wanted if n not in objs]
    if missing:
        raise GeometryError(f"unknown collision geometry name(s) {missing}; have {list(objs)}")
    bodies = []
    for n in wanted:
        o = objs[n]
        frame = model.frames[o.parentFrame]
        if frame.parentJoint != o.parentJoint:  # parentFrame unset: use the joint's own frame
            frame = model.frames[model.getFrameId(model.names[o.parentJoint])]
        # Geometry placement is relative to the parent joint; express it in the parent frame.
        rel = frame.placement.inverse() * o.placement
        t, Rr = np.array(rel.translation), np.array(rel.rotation)

        def pose(q, fname=frame.name, t=t, Rr=Rr):
            pf, Rf = robot.frame_position(fname, q), robot.frame_rotation(fname, q)
            return pf + Rf @ t, Rf @ Rr

        bodies.append(CollisionBody(n, _coal_shape(o.geometry), pose, int(robot.nq)))
    return bodies
