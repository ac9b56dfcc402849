"""Signed distances of primitive pairs in pure casadi (exact gradients and Hessians).

Every function accepts casadi SX/MX expressions or numbers and returns a casadi scalar, so a
Problem can use it directly (SX) and Ipopt gets exact second derivatives.

Nonsmooth points (the distance itself is nonsmooth there; casadi returns one one-sided
derivative):

* sphere–sphere: coincident centres.
* point/sphere–box: inside, the medial surfaces (points equidistant from two faces); outside,
  the gradient is continuous but the Hessian jumps where the nearest feature changes between
  face, edge and corner regions. Across the surface inside a face region it is smooth.
* capsule–capsule: where the core segments intersect (the formula gives −(r1 + r2) there,
  which is *not* the penetration depth), parallel segments (the closest pair is not unique), and
  Hessian jumps where an end point becomes the closest point.
* point–convex polygon: as for the box, plus the vertices of the polygon themselves.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from toolkit.errors import GeometryError
from toolkit.geometry.shapes import as_points


def _col(x, n: int | None = None):
    x = x if isinstance(x, ca.SX | ca.MX) else ca.DM(np.asarray(x, dtype=float))
    x = ca.reshape(x, x.numel(), 1)
    if n is not None and x.numel() != n:
        raise GeometryError(f"expected a {n}-vector, got {x.numel()} entries")
    return x


def safe_norm(v):
    """Euclidean norm with finite (zero) derivatives at v = 0 ("double where" guard)."""
    s = ca.sumsqr(v)
    return ca.if_else(s > 0, ca.sqrt(ca.if_else(s > 0, s, 1.0)), 0.0)


def _check_radius(r, what):
    if isinstance(r, int | float | np.floating) and (not np.isfinite(r) or r < 0):
        raise GeometryError(f"{what} must be finite and >= 0, got {r}")
    return r


def rot2(theta):
    """2x2 rotation matrix of angle ``theta`` [rad] (casadi)."""
    c, s = ca.cos(theta), ca.sin(theta)
    return ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))


def sphere_sphere(c1, r1, c2, r2):
    """Signed distance [m] between spheres (centres c1, c2 [m], radii r1, r2 [m]); 2D or 3D."""
    c1, c2 = _col(c1), _col(c2)
    if c1.numel() != c2.numel():
        raise GeometryError(f"sphere centres have {c1.numel()} and {c2.numel()} entries")
    return safe_norm(c1 - c2) - _check_radius(r1, "r1") - _check_radius(r2, "r2")


def _box_sdf(x_local, half_extents):
    h = _col(half_extents)
    numeric = isinstance(half_extents, np.ndarray | list | tuple)
    if numeric and np.any(np.asarray(half_extents) <= 0):
        raise GeometryError(f"box half extents must be > 0, got {np.asarray(half_extents)}")
    qv = ca.fabs(x_local) - h
    outside = safe_norm(ca.fmax(qv, 0))
    inside = ca.fmin(ca.mmax(qv), 0)
    return outside + inside


def point_box(p, center, R, half_extents):
    """Signed distance [m] from a point to a box in 3D (exact Euclidean SDF).

    Args:
        p: point (3,) [m].
        center: box centre (3,) [m].
        R: box rotation (3, 3) (columns: box axes in the world).
        half_extents: half side lengths (3,) [m].
    """
    p, c = _col(p, 3), _col(center, 3)
    R = R if isinstance(R, ca.SX | ca.MX) else ca.DM(np.asarray(R, dtype=float))
    if R.shape != (3, 3):
        raise GeometryError(f"box rotation must be 3x3, got {R.shape}")
    if _col(half_extents).numel() != 3:
        raise GeometryError("box half extents must have 3 entries")
    return _box_sdf(R.T @ (p - c), half_extents)


def sphere_box(c, r, center, R, half_extents):
    """Signed distance [m] between a sphere (centre c, radius r [m]) and a box (3D)."""
    return point_box(c, center, R, half_extents) - _check_radius(r, "sphere radius")


def point_box_2d(p, center, theta, half_extents):
    """Signed distance [m] from a point to a rectangle in the plane.

    Args:
        p: point (2,) [m].
        center: rectangle centre (2,) [m].
        theta: rectangle yaw [rad] (may be a decision variable).
        half_extents: half side lengths (2,) [m].
    """
    p, c = _col(p, 2), _col(center, 2)
    if _col(half_extents).numel() != 2:
        raise GeometryError("rectangle half extents must have 2 entries")
    return _box_sdf(rot2(theta).T @ (p - c), half_extents)


def disk_box_2d(c, r, center, theta, half_extents):
    """Signed distance [m] between a disk (centre c, radius r [m]) and a rectangle."""
    return point_box_2d(c, center, theta, half_extents) - _check_radius(r, "disk radius")


def _clamp01(x):
    return ca.fmin(ca.fmax(x, 0.0), 1.0)


def segment_segment_params(a1, b1, a2, b2):
    """Parameters (s, t) in [0, 1] of the closest points a1 + s(b1 − a1), a2 + t(b2 − a2).

    Ericson's clamped closed form; parallel segments take s = 0 (then t, then s re-clamped).
    Both segments must have non-zero length.
    """
    a1, b1, a2, b2 = (_col(v) for v in (a1, b1, a2, b2))
    d1, d2, r = b1 - a1, b2 - a2, a1 - a2
    a, e, b = ca.dot(d1, d1), ca.dot(d2, d2), ca.dot(d1, d2)
    c, f = ca.dot(d1, r), ca.dot(d2, r)
    denom = a * e - b * b
    ok = denom > 1e-12 * a * e
    s = ca.if_else(ok, _clamp01((b * f - c * e) / ca.if_else(ok, denom, 1.0)), 0.0)
    t = (b * s + f) / e
    s = ca.if_else(t < 0, _clamp01(-c / a), ca.if_else(t > 1, _clamp01((b - c) / a), s))
    t = _clamp01(t)
    return s, t


def segment_segment(a1, b1, a2, b2):
    """Distance [m] between segments [a1, b1] and [a2, b2] (2D or 3D)."""
    a1, b1, a2, b2 = (_col(v) for v in (a1, b1, a2, b2))
    if len({v.numel() for v in (a1, b1, a2, b2)}) != 1:
        raise GeometryError("segment end points must all have the same dimension")
    for lo, hi, k in ((a1, b1, 1), (a2, b2, 2)):
        if isinstance(lo, ca.DM) and isinstance(hi, ca.DM) and float(ca.norm_2(hi - lo)) == 0:
            raise GeometryError(f"segment {k} has zero length (use sphere distances instead)")
    s, t = segment_segment_params(a1, b1, a2, b2)
    return safe_norm((a1 + s * (b1 - a1)) - (a2 + t * (b2 - a2)))


def capsule_capsule(a1, b1, r1, a2, b2, r2):
    """Signed distance [m] between capsules (core segments [a_i, b_i], radii r_i [m]).

    Equals the true signed distance while the core segments do not intersect.
    """
    return segment_segment(a1, b1, a2, b2) - _check_radius(r1, "r1") - _check_radius(r2, "r2")


def convex_polygon(vertices) -> np.ndarray:
    """Validate a convex polygon (m, 2) and return its vertices counter-clockwise.

    Raises:
        GeometryError: wrong shape, fewer than 3 vertices, zero area, repeated or collinear
            vertices, or a non-convex polygon.
    """
    v = as_points(vertices, 2, "polygon")
    area2 = np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    if abs(area2) < 1e-14:
        raise GeometryError("polygon has zero area")
    if area2 < 0:
        v = v[::-1].copy()
    e = np.roll(v, -1, axis=0) - v
    if np.any(np.linalg.norm(e, axis=1) < 1e-12):
        raise GeometryError("polygon has repeated consecutive vertices")
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    if np.any(cross <= 1e-14 * np.max(np.abs(cross))):
        raise GeometryError("polygon is not strictly convex (a reflex or collinear vertex)")
    return v


def point_polygon(p, vertices, center=(0.0, 0.0), theta=0.0):
    """Signed distance [m] from a point to a convex polygon in the plane (exact SDF).

    Args:
        p: point (2,) [m].
        vertices: (m, 2) polygon vertices [m] in the polygon frame (numbers, either order).
        center: polygon frame origin in the world (2,) [m] (may be symbolic).
        theta: polygon frame yaw [rad] (may be symbolic).

    Raises:
        GeometryError: see :func:`convex_polygon`.
    """
    v = convex_polygon(vertices)
    x = rot2(theta).T @ (_col(p, 2) - _col(center, 2))
    hp, seg = [], []
    for i in range(len(v)):
        vi, vj = v[i], v[(i + 1) % len(v)]
        e = vj - vi
        n = np.array([e[1], -e[0]]) / np.linalg.norm(e)  # outward for counter-clockwise order
        rel = x - ca.DM(vi)
        h = ca.dot(ca.DM(n), rel)
        t = ca.dot(ca.DM(e), rel) / float(e @ e)
        corner = ca.if_else(t < 0, safe_norm(rel), safe_norm(x - ca.DM(vj)))
        hp.append(h)
        seg.append(ca.if_else(ca.logic_and(t >= 0, t <= 1), ca.fabs(h), corner))
    inside = ca.mmax(ca.vertcat(*hp))
    return ca.if_else(inside <= 0, inside, ca.mmin(ca.vertcat(*seg)))


def disk_polygon(c, r, vertices, center=(0.0, 0.0), theta=0.0):
    """Signed distance [m] between a disk (centre c (2,), radius r [m]) and a convex polygon."""
    return point_polygon(c, vertices, center, theta) - _check_radius(r, "disk radius")
