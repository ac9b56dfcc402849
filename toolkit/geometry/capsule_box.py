"""Exact signed distance between a capsule and a rectangle in the plane, in pure casadi.

For a segment S = [a, b] and a rectangle P (both convex):

* separated: the closest pair always involves a vertex of one shape, so the distance is
  ``min(sdf_P(a), sdf_P(b), min_i dist(v_i, S))`` over the four corners v_i;
* overlapping: the penetration depth of two convex polygons is attained along an edge normal
  (separating-axis theorem), so the signed distance is the largest gap over the rectangle's two
  axes and the segment's normal, which is <= 0 exactly when the shapes overlap.

The two branches meet continuously at contact (both are 0 there). A capsule of radius r is the
segment grown by r: its signed distance is the segment's minus r. Unlike summing edge-wise
distances, this stays correct when a long link crosses a small box with both end points
outside it (the crossing branch is negative).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from toolkit.errors import GeometryError
from toolkit.geometry.analytic import _box_sdf, _col, rot2, safe_norm

CORNERS = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
"""Signs of the rectangle corners in its own frame (times the half extents)."""


def _point_segment(p, a, b):
    d = b - a
    t = ca.fmin(ca.fmax(ca.dot(p - a, d) / ca.fmax(ca.dot(d, d), 1e-300), 0.0), 1.0)
    return safe_norm(p - (a + t * d))


def segment_box_2d(a, b, center, theta, half_extents):
    """Signed distance [m] between the segment [a, b] and a rectangle in the plane.

    Args:
        a: segment start (2,) [m] (casadi or numbers).
        b: segment end (2,) [m]; must differ from a.
        center: rectangle centre (2,) [m].
        theta: rectangle yaw [rad].
        half_extents: half side lengths (2,) [m], numbers > 0.

    Returns:
        casadi scalar: distance when separated, minus the penetration depth when overlapping.

    Raises:
        GeometryError: wrong sizes or non-positive half extents.
    """
    h = np.asarray(half_extents, dtype=float).ravel()
    if h.size != 2 or not np.all(np.isfinite(h)) or np.any(h <= 0):
        raise GeometryError(f"rectangle half extents must be 2 numbers > 0 [m], got {h}")
    Rt = rot2(theta).T
    c = _col(center, 2)
    al, bl = Rt @ (_col(a, 2) - c), Rt @ (_col(b, 2) - c)
    # separated branch
    terms = [_box_sdf(al, h), _box_sdf(bl, h)]
    terms += [_point_segment(ca.DM(s * h), al, bl) for s in CORNERS]
    d_sep = ca.mmin(ca.vertcat(*terms))
    # overlapping branch: largest gap along the candidate separating axes
    gaps = []
    for k in range(2):  # rectangle axes
        lo, hi = ca.fmin(al[k], bl[k]), ca.fmax(al[k], bl[k])
        gaps.append(ca.fmax(lo - h[k], -h[k] - hi))
    d = bl - al
    n = ca.vertcat(-d[1], d[0]) / safe_norm(d)  # segment normal
    s = ca.dot(n, al)  # the segment projects to a single value on its normal
    extent = h[0] * ca.fabs(n[0]) + h[1] * ca.fabs(n[1])
    gaps.append(ca.fabs(s) - extent)
    d_sat = ca.mmax(ca.vertcat(*gaps))
    return ca.if_else(d_sat > 0, d_sep, d_sat)


def capsule_box_2d(a, b, radius, center, theta, half_extents):
    """Signed distance [m] between a planar capsule (core [a, b], radius [m]) and a rectangle.

    See :func:`segment_box_2d` for the arguments; exact in separation and in penetration.
    """
    r = float(radius)
    if not np.isfinite(r) or r < 0:
        raise GeometryError(f"capsule radius must be finite and >= 0 [m], got {radius}")
    return segment_box_2d(a, b, center, theta, half_extents) - r
