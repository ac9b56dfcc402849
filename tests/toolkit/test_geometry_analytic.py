"""Analytic distances (spheres, boxes, capsules, polygons) against Coal, with exact derivatives."""

import casadi as ca
import numpy as np
import pytest

from toolkit.errors import GeometryError
from toolkit.geometry import (
    CollisionBody,
    box,
    capsule,
    capsule_capsule,
    disk_box_2d,
    disk_polygon,
    point_polygon,
    prism,
    query,
    rot_z,
    sphere,
    sphere_box,
    sphere_sphere,
)
from toolkit.solve import solve

RNG = np.random.default_rng(11)
HEX = np.array([[0.3, 0.0], [0.15, 0.26], [-0.15, 0.26], [-0.3, 0.0], [-0.15, -0.26], [0.1, -0.3]])


def _random_rotation():
    q = RNG.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _check_derivatives(fun, x0, hess_atol=1e-5):
    """Gradient vs FD of values, Hessian vs FD of gradients; returns the value."""
    x = ca.SX.sym("x", len(x0))
    d = fun(x)
    F = ca.Function("F", [x], [d, ca.gradient(d, x), ca.hessian(d, x)[0]])
    v, g, H = (np.asarray(o) for o in F(x0))
    h = 1e-6
    E = np.eye(len(x0))
    fd_g = np.array([(float(F(x0 + h * e)[0]) - float(F(x0 - h * e)[0])) / (2 * h) for e in E])
    np.testing.assert_allclose(g.ravel(), fd_g, atol=1e-7)
    h = 1e-5
    fd_H = np.column_stack(
        [(np.asarray(F(x0 + h * e)[1]) - np.asarray(F(x0 - h * e)[1])).ravel() / (2 * h) for e in E]
    )
    np.testing.assert_allclose(H, fd_H, atol=hess_atol)
    return float(v.item())


def test_sphere_sphere_matches_coal_and_its_derivatives_are_exact():
    for _ in range(10):
        c2 = RNG.normal(size=3) * 0.3
        x0 = RNG.normal(size=3) * 0.3
        d = _check_derivatives(lambda c, c2=c2: sphere_sphere(c, 0.1, c2, 0.15), x0)
        ref = query(sphere(0.1), x0, np.eye(3), sphere(0.15), c2, np.eye(3)).distance
        assert d == pytest.approx(ref, abs=1e-12)


def test_sphere_box_matches_coal_outside_and_in_penetration():
    half = np.array([0.2, 0.15, 0.1])
    R = _random_rotation()
    c = np.array([0.1, -0.2, 0.05])
    signs = {"out": 0, "in": 0}
    for k in range(40):
        x0 = c + RNG.normal(size=3) * (0.3 if k % 2 else 0.08)
        d = _check_derivatives(lambda p: sphere_box(p, 0.05, c, R, half), x0)
        ref = query(sphere(0.05), x0, np.eye(3), box(2 * half), c, R).distance
        assert d == pytest.approx(ref, abs=1e-9)
        signs["in" if d < 0 else "out"] += 1
    assert signs["in"] >= 5 and signs["out"] >= 5


def test_disk_rectangle_in_the_plane_matches_coal_with_a_tall_box_and_symbolic_yaw():
    half = np.array([0.2, 0.1])
    c = np.array([0.3, 0.1])
    for k in range(30):
        x0 = np.r_[c + RNG.normal(size=2) * (0.25 if k % 2 else 0.06), RNG.uniform(-3, 3)]
        d = _check_derivatives(lambda z: disk_box_2d(z[:2], 0.04, c, z[2], half), x0)
        rect = box([0.4, 0.2, 2.0])
        ref = query(sphere(0.04), np.r_[x0[:2], 0], np.eye(3), rect, np.r_[c, 0], rot_z(x0[2]))
        ref = ref.distance
        assert d == pytest.approx(ref, abs=1e-9)


def _capsule_ends(p, R, length):
    axis = R[:, 2] * length / 2
    return p - axis, p + axis


def test_capsule_capsule_matches_coal_while_core_segments_are_disjoint():
    n_pen = 0
    for _ in range(40):
        R1, R2 = _random_rotation(), _random_rotation()
        p1, p2 = RNG.normal(size=3) * 0.1, RNG.normal(size=3) * 0.1 + [0.25, 0, 0]
        a1, b1 = _capsule_ends(p1, R1, 0.4)
        a2, b2 = _capsule_ends(p2, R2, 0.3)
        x0 = np.r_[a1, b1]
        d = _check_derivatives(
            lambda x, a2=a2, b2=b2: capsule_capsule(x[:3], x[3:], 0.05, a2, b2, 0.07), x0
        )
        if d + 0.12 < 1e-3:  # segments (nearly) intersect: formula is not the depth there
            continue
        ref = query(capsule(0.05, 0.4), p1, R1, capsule(0.07, 0.3), p2, R2).distance
        assert d == pytest.approx(ref, abs=1e-8)
        n_pen += d < 0
    assert n_pen >= 5


def test_point_and_disk_to_convex_polygon_match_coal_prism():
    center, theta = np.array([0.1, -0.05]), 0.4
    shape = prism(HEX)
    inside = 0
    for k in range(40):
        x0 = center + RNG.normal(size=2) * (0.4 if k % 2 else 0.1)
        d = _check_derivatives(lambda z: disk_polygon(z, 0.03, HEX, center, theta), x0)
        ref = query(
            sphere(0.03), np.r_[x0, 0], np.eye(3), shape, np.r_[center, 0], rot_z(theta)
        ).distance
        assert d == pytest.approx(ref, abs=1e-9)
        inside += d < -0.03
    assert inside >= 3


def test_point_polygon_accepts_symbolic_polygon_pose_with_exact_hessian():
    x0 = np.array([0.5, 0.2, 0.1, -0.1, 0.7])  # point (2), polygon centre (2), yaw
    d = _check_derivatives(lambda z: point_polygon(z[:2], HEX, z[2:4], z[4]), x0)
    ref = query(
        sphere(1e-9), np.r_[x0[:2], 0], np.eye(3), prism(HEX), np.r_[x0[2:4], 0], rot_z(x0[4])
    ).distance
    assert d == pytest.approx(ref, abs=1e-8)


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.array([[0, 0], [1, 0], [0.2, 0.2], [0, 1]]), "not strictly convex"),
        (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), r"expected shape \(m, 2\)"),
        (np.array([[0, 0], [1, 0]]), "at least 3 points"),
        (np.array([[0, 0], [1, 1], [2, 2]]), "zero area"),
        (np.array([[0, 0], [1, 0], [np.nan, 1]]), "non-finite"),
    ],
)
def test_bad_polygons_raise_geometry_error_naming_the_problem(bad, match):
    with pytest.raises(GeometryError, match=match):
        point_polygon(ca.SX.sym("p", 2), bad)


def test_negative_radii_and_zero_length_segments_raise():
    with pytest.raises(GeometryError, match="r1"):
        sphere_sphere([0, 0, 0], -0.1, [1, 0, 0], 0.1)
    with pytest.raises(GeometryError, match="zero length"):
        capsule_capsule([0, 0, 0], [0, 0, 0], 0.1, [1, 0, 0], [1, 1, 0], 0.1)
    with pytest.raises(GeometryError, match="half extents"):
        sphere_box([0, 0, 0], 0.1, [0, 0, 0], np.eye(3), [0.1, -0.1, 0.1])


def test_disk_passes_the_square_with_the_analytic_point_polygon_distance(passage):
    prob, ph, pos = passage.point_problem()
    ph.path(passage.MARGIN - disk_polygon(pos, passage.RADIUS, passage.SQUARE))
    plan = solve(prob, guess={"pos": passage.guess_path()})
    passage.check(plan, CollisionBody.planar_point("disk", sphere(passage.RADIUS), nq=2))
