"""Signed distance between Coal shapes as a casadi function with exact gradients (Callback)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import coal
import numpy as np

from toolkit.errors import GeometryError
from toolkit.geometry.shapes import CollisionBody, Obstacle

NPOSE = 24
"""Size of the callback input: [p1 (3); vec(R1) (9); p2 (3); vec(R2) (9)], column-major vec."""

HESSIAN_MODES = ("kinematic", "fd")

_ALIVE: list = []  # casadi keeps raw pointers to Python callbacks: keep every one alive here


@dataclass
class DistanceQuery:
    """Result of one signed-distance query.

    Attributes:
        distance: signed distance [m] (negative in penetration).
        point1: witness point on shape 1 (3,) [m], world frame.
        point2: witness point on shape 2 (3,) [m], world frame.
        normal: unit normal (3,) from shape 1 to shape 2; ``point2 - point1 = distance * normal``.
    """

    distance: float
    point1: np.ndarray
    point2: np.ndarray
    normal: np.ndarray


def distance_request(tolerance: float = 1e-12) -> coal.DistanceRequest:
    """Coal request for signed distance with tight GJK/EPA tolerances."""
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    req.gjk_tolerance = tolerance
    req.epa_tolerance = tolerance
    return req


def query(shape1, p1, R1, shape2, p2, R2, request=None) -> DistanceQuery:
    """Signed distance between two Coal shapes at numeric world poses.

    Args:
        shape1: Coal collision geometry 1.
        p1: position (3,) [m] of shape 1.
        R1: rotation (3, 3) of shape 1.
        shape2: Coal collision geometry 2.
        p2: position (3,) [m] of shape 2.
        R2: rotation (3, 3) of shape 2.
        request: a ``coal.DistanceRequest`` (default: :func:`distance_request`).
    """
    T1 = coal.Transform3s(np.asarray(R1, dtype=float), np.asarray(p1, dtype=float).ravel())
    T2 = coal.Transform3s(np.asarray(R2, dtype=float), np.asarray(p2, dtype=float).ravel())
    res = coal.DistanceResult()
    d = coal.distance(shape1, T1, shape2, T2, request or distance_request(), res)
    w1, w2 = np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2())
    n = np.array(res.normal, dtype=float)
    if not np.all(np.isfinite(n)) or np.linalg.norm(n) < 0.5:
        gap = w2 - w1
        n = gap / np.linalg.norm(gap) if np.linalg.norm(gap) > 0 else np.zeros(3)
    return DistanceQuery(float(d), w1, w2, n)


def _split(pose: np.ndarray):
    pose = np.asarray(pose, dtype=float).ravel()
    R1 = pose[3:12].reshape(3, 3, order="F")
    R2 = pose[15:24].reshape(3, 3, order="F")
    return pose[0:3], R1, pose[12:15], R2


def pose_gradient(q: DistanceQuery, p1, R1, p2, R2) -> np.ndarray:
    """Exact ∂d/∂pose (24,) from witness points and normal (envelope theorem).

    With the witness points fixed on the bodies, ``w_i = p_i + R_i c_i``, the distance moves as
    ``δd = nᵀ(δw2 − δw1)``, so ``∂d/∂p1 = −n``, ``∂d/∂R1 = −n c1ᵀ``, ``∂d/∂p2 = n``,
    ``∂d/∂R2 = n c2ᵀ``. Chained with casadi kinematics this is ``nᵀ(J_p2 − J_p1)``.
    """
    n = q.normal
    c1 = np.asarray(R1).T @ (q.point1 - np.asarray(p1).ravel())
    c2 = np.asarray(R2).T @ (q.point2 - np.asarray(p2).ravel())
    return np.concatenate(
        [-n, (-np.outer(n, c1)).ravel(order="F"), n, np.outer(n, c2).ravel(order="F")]
    )


class _Engine:
    """Coal queries on flat pose vectors with a one-entry cache (eval and Jacobian share it)."""

    def __init__(self, shape1, shape2, tolerance: float):
        self.shape1, self.shape2 = shape1, shape2
        self.request = distance_request(tolerance)
        self._key, self._val = None, None

    def evaluate(self, pose) -> tuple[float, np.ndarray]:
        pose = np.asarray(pose, dtype=float).ravel()
        key = pose.tobytes()
        if key != self._key:
            p1, R1, p2, R2 = _split(pose)
            q = query(self.shape1, p1, R1, self.shape2, p2, R2, self.request)
            self._key, self._val = key, (q.distance, pose_gradient(q, p1, R1, p2, R2))
        return self._val


class _HessianCallback(ca.Callback):
    """Jacobian of the gradient callback: zero ('kinematic') or central differences ('fd')."""

    def __init__(self, name, engine: _Engine, mode: str, step: float, opts):
        ca.Callback.__init__(self)
        self.engine, self.mode, self.step = engine, mode, step
        self.construct(name, opts)

    def get_n_in(self):
        return 3

    def get_n_out(self):
        return 2

    def get_sparsity_in(self, i):
        shapes = [(NPOSE, 1), (1, 1), (1, NPOSE)]
        return ca.Sparsity.dense(*shapes[i])

    def get_sparsity_out(self, i):
        if i == 1:
            return ca.Sparsity(NPOSE, 1)
        return ca.Sparsity.dense(NPOSE, NPOSE) if self.mode == "fd" else ca.Sparsity(NPOSE, NPOSE)

    def eval(self, arg):
        if self.mode != "fd":
            return [ca.DM(ca.Sparsity(NPOSE, NPOSE)), ca.DM(ca.Sparsity(NPOSE, 1))]
        x = np.asarray(arg[0], dtype=float).ravel()
        H = np.zeros((NPOSE, NPOSE))
        for k in range(NPOSE):
            e = np.zeros(NPOSE)
            e[k] = self.step
            gp = self.engine.evaluate(x + e)[1]
            gm = self.engine.evaluate(x - e)[1]
            H[:, k] = (gp - gm) / (2 * self.step)
        return [ca.DM(0.5 * (H + H.T)), ca.DM(ca.Sparsity(NPOSE, 1))]


class _GradientCallback(ca.Callback):
    """Jacobian (1 x 24) of the distance callback with respect to the pose vector."""

    def __init__(self, name, engine: _Engine, mode: str, step: float, opts):
        ca.Callback.__init__(self)
        self.engine, self.mode, self.step = engine, mode, step
        self.hessian_cb = None
        self.construct(name, opts)

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(NPOSE, 1) if i == 0 else ca.Sparsity.dense(1, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(1, NPOSE)

    def eval(self, arg):
        return [ca.DM(self.engine.evaluate(arg[0])[1]).T]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self.hessian_cb = _HessianCallback(name, self.engine, self.mode, self.step, opts)
        _ALIVE.append(self.hessian_cb)
        return self.hessian_cb


class SignedDistanceCallback(ca.Callback):
    """casadi Callback ``d(pose)`` for a pair of Coal shapes, pose = [p1; vec(R1); p2; vec(R2)].

    The Jacobian is exact (witness points and normal). Second derivatives: with
    ``hessian="kinematic"`` the curvature of d in the pose is taken as zero (the curvature of the
    kinematics, chained by casadi, is still exact); ``hessian="fd"`` adds central differences of
    the exact gradient (48 Coal queries per Hessian evaluation), which may save a few Ipopt
    iterations but costs more per iteration; hence "kinematic" is the default.
    """

    def __init__(self, shape1, shape2, name="signed_distance", hessian="kinematic",
                 tolerance: float = 1e-12, fd_step: float = 1e-6, opts=None):  # fmt: skip
        if hessian not in HESSIAN_MODES:
            raise GeometryError(f"hessian must be one of {HESSIAN_MODES}, got {hessian!r}")
        for s in (shape1, shape2):
            if not isinstance(s, coal.CollisionGeometry):
                raise GeometryError(f"{name}: {type(s).__name__} is not a Coal geometry")
            if isinstance(s, coal.BVHModelBase):
                raise GeometryError(f"{name}: meshes have no signed distance; use convex_mesh()")
        ca.Callback.__init__(self)
        self.engine = _Engine(shape1, shape2, tolerance)
        self.mode, self.step = hessian, fd_step
        self.gradient_cb = None
        self.construct(name, opts or {})

    def get_n_in(self):
        """Number of inputs (the 24-vector pose)."""
        return 1

    def get_n_out(self):
        """Number of outputs (the distance)."""
        return 1

    def get_sparsity_in(self, i):
        """Dense 24 x 1 pose input."""
        return ca.Sparsity.dense(NPOSE, 1)

    def get_sparsity_out(self, i):
        """Dense scalar output."""
        return ca.Sparsity.dense(1, 1)

    def eval(self, arg):
        """Signed distance [m] at a numeric pose vector."""
        return [ca.DM(self.engine.evaluate(arg[0])[0])]

    def has_jacobian(self):
        """The Jacobian is provided."""
        return True

    def get_jacobian(self, name, inames, onames, opts):
        """Exact Jacobian callback (kept alive on self)."""
        self.gradient_cb = _GradientCallback(name, self.engine, self.mode, self.step, opts)
        _ALIVE.append(self.gradient_cb)
        return self.gradient_cb


def pose_vector(p, R):
    """Flatten a pose (p (3,), R (3, 3)) to the 12-vector ``[p; vec(R)]`` (column-major)."""
    return ca.vertcat(ca.reshape(p, 3, 1), ca.reshape(R, 9, 1))


def signed_distance(shape1, pose1, shape2, pose2, name="signed_distance", **kwargs):
    """Signed distance [m] between two shapes at casadi poses, as an MX expression.

    Args:
        shape1: Coal geometry 1.
        pose1: (p, R) of shape 1, MX expressions or numbers.
        shape2: Coal geometry 2.
        pose2: (p, R) of shape 2.
        name: callback name.
        **kwargs: ``hessian``, ``tolerance``, ``fd_step`` of :class:`SignedDistanceCallback`.

    Returns:
        MX scalar; the callback is kept alive by this module.
    """
    cb = SignedDistanceCallback(shape1, shape2, name=name, **kwargs)
    _ALIVE.append(cb)
    x = ca.vertcat(pose_vector(*[ca.MX(v) for v in pose1]), pose_vector(*[ca.MX(v) for v in pose2]))
    return cb(x)


def distance_function(body: CollisionBody, other, name: str | None = None, **kwargs) -> ca.Function:
    """Build the casadi Function ``q -> d`` [m], signed distance of a body to an obstacle or body.

    The gradient is exact: ``∂d/∂q = nᵀ (J_p2 − J_p1)`` at the witness points, obtained by
    chaining :func:`pose_gradient` with the casadi kinematics of ``body.pose``.

    Args:
        body: the moving :class:`CollisionBody`.
        other: an :class:`Obstacle` or a second :class:`CollisionBody` (same q).
        name: Function name (default ``d_<body>_<other>``).
        **kwargs: ``hessian`` ("kinematic" or "fd"), ``tolerance``, ``fd_step``.
    """
    if not isinstance(body, CollisionBody):
        raise GeometryError(f"distance_function: body must be a CollisionBody, got {type(body)}")
    if not isinstance(other, Obstacle | CollisionBody):
        raise GeometryError(
            f"distance_function: other must be an Obstacle or CollisionBody, got {type(other)}"
        )
    name = name or f"d_{body.name}_{other.name}"
    q = ca.MX.sym("q", body.nq)
    p1, R1 = body.pose_function()(q)
    if isinstance(other, Obstacle):
        p2, R2 = ca.MX(ca.DM(other.position)), ca.MX(ca.DM(other.rotation))
    else:
        if other.nq != body.nq:
            raise GeometryError(f"{name}: bodies have different nq ({body.nq}, {other.nq})")
        p2, R2 = other.pose_function()(q)
    d = signed_distance(body.shape, (p1, R1), other.shape, (p2, R2), name=f"cb_{name}", **kwargs)
    return ca.Function(name, [q], [d], ["q"], ["d"])
