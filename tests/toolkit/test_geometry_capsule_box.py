"""Planar capsule-rectangle signed distance against Coal (horizontal capsule, tall box)."""

import casadi as ca
import coal
import numpy as np
import pytest

from toolkit.errors import GeometryError
from toolkit.geometry.capsule_box import capsule_box_2d, segment_box_2d

HALF = np.array([0.08, 0.05])  # rectangle half extents [m]


def coal_distance(a, b, radius, center, theta):
    """Coal's signed distance between the capsule lying in z = 0 and a 10 m tall box."""
    d = np.r_[b - a, 0.0]
    length = np.linalg.norm(d)
    z = d / length  # the capsule's axis is its local z
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    R_cap = np.column_stack([x, np.cross(z, x), z])
    T_cap = coal.Transform3s(R_cap, np.r_[(a + b) / 2, 0.0])
    c, s = np.cos(theta), np.sin(theta)
    T_box = coal.Transform3s(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]), np.r_[center, 0.0])
    res = coal.DistanceResult()
    cap, box = coal.Capsule(radius, length), coal.Box(2 * HALF[0], 2 * HALF[1], 10.0)
    coal.distance(cap, T_cap, box, T_box, coal.DistanceRequest(), res)
    return res.min_distance


def casadi_distance(a, b, radius, center, theta):
    return float(capsule_box_2d(ca.DM(a), ca.DM(b), radius, ca.DM(center), theta, HALF))


def test_signed_distance_matches_coal_when_separated_touching_crossing_and_inside():
    rng = np.random.default_rng(7)
    signs = set()
    for _ in range(200):
        a, b = rng.uniform(-0.25, 0.25, (2, 2))
        if np.linalg.norm(b - a) < 0.02:
            continue
        center, theta, r = rng.uniform(-0.05, 0.05, 2), rng.uniform(-np.pi, np.pi), 0.01
        ref = coal_distance(a, b, r, center, theta)
        assert casadi_distance(a, b, r, center, theta) == pytest.approx(ref, abs=1e-7)
        signs.add(np.sign(ref))
    assert signs == {-1.0, 1.0}  # both branches were exercised


def test_a_long_link_crossing_a_small_box_with_both_ends_outside_is_in_penetration():
    a, b = np.array([-0.5, 0.0]), np.array([0.5, 0.0])
    d = float(segment_box_2d(ca.DM(a), ca.DM(b), ca.DM([0.0, 0.01]), 0.0, HALF))
    assert d == pytest.approx(-(HALF[1] - 0.01), abs=1e-12)  # pushed out along -y
    assert casadi_distance(a, b, 0.0, np.array([0.0, 0.01]), 0.0) == pytest.approx(
        coal_distance(a, b, 1e-9, np.array([0.0, 0.01]), 0.0), abs=1e-7
    )


def test_the_gradient_matches_finite_differences_away_from_branch_switches():
    p = ca.SX.sym("p", 2)
    d = capsule_box_2d(p, ca.DM([0.3, 0.2]), 0.01, ca.DM([0.0, 0.0]), 0.3, HALF)
    f = ca.Function("f", [p], [d, ca.gradient(d, p)])
    x0, eps = np.array([0.2, -0.15]), 1e-6
    fd = [(float(f(x0 + eps * e)[0]) - float(f(x0 - eps * e)[0])) / (2 * eps) for e in np.eye(2)]
    np.testing.assert_allclose(np.array(f(x0)[1]).ravel(), fd, atol=1e-7)


def test_bad_rectangles_and_radii_are_refused():
    with pytest.raises(GeometryError, match="half extents"):
        segment_box_2d(ca.DM([0, 0]), ca.DM([1, 0]), ca.DM([0, 0]), 0.0, [0.1, -0.1])
    with pytest.raises(GeometryError, match="radius"):
        capsule_box_2d(ca.DM([0, 0]), ca.DM([1, 0]), -0.1, ca.DM([0, 0]), 0.0, HALF)
