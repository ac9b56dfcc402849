"""The one limit-surface definition: numpy and casadi paths agree and follow the ellipsoid."""

import casadi as ca
import numpy as np

from tasks.pushing.limit_surface import (
    limit_surface_twist,
    limit_surface_twist_sx,
    point_mobility,
    point_velocity,
)


def test_numpy_and_casadi_twists_agree_on_random_contacts():
    rng = np.random.default_rng(0)
    p, f = rng.normal(0, 0.05, (50, 2)), rng.normal(0, 3, (50, 2))
    c = 0.034
    ps, fs = ca.SX.sym("p", 2), ca.SX.sym("f", 2)
    fun = ca.Function("tw", [ps, fs], [limit_surface_twist_sx(ps, fs, c)])
    via_casadi = np.array([np.asarray(fun(pi, fi)).ravel() for pi, fi in zip(p, f, strict=True)])
    np.testing.assert_allclose(limit_surface_twist(p, f, c), via_casadi, rtol=1e-14, atol=1e-14)


def test_twist_is_the_gradient_of_the_ellipsoidal_limit_surface():
    """v ~ dH/dw for H = fx^2 + fy^2 + (m / c)^2, m = p x f (differentiated by casadi)."""
    w, c = ca.SX.sym("w", 3), 0.05
    grad = ca.Function("g", [w], [ca.gradient(w[0] ** 2 + w[1] ** 2 + (w[2] / c) ** 2, w)])
    rng = np.random.default_rng(1)
    for _ in range(10):
        p, f = rng.normal(0, 0.05, 2), rng.normal(0, 3, 2)
        m = p[0] * f[1] - p[1] * f[0]
        g = np.asarray(grad([f[0], f[1], m])).ravel()
        np.testing.assert_allclose(limit_surface_twist(p, f, c), 0.5 * g, rtol=1e-12)


def test_point_mobility_maps_forces_to_the_contact_point_velocity():
    rng = np.random.default_rng(2)
    p, f = rng.normal(0, 0.05, (20, 2)), rng.normal(0, 3, (20, 2))
    c = 0.04
    A = point_mobility(p, c)
    direct = point_velocity(p, limit_surface_twist(p, f, c))
    np.testing.assert_allclose(np.einsum("pij,pj->pi", A, f), direct, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(A, np.swapaxes(A, 1, 2), atol=1e-15)  # J L J^T is symmetric
    assert np.all(np.linalg.eigvalsh(A) > 0)
    # finite differences of the contact point's velocity in the force
    eps = 1e-6
    for k in range(2):
        df = np.zeros(2)
        df[k] = eps
        fd = (point_velocity(p, limit_surface_twist(p, f + df, c)) - direct) / eps
        np.testing.assert_allclose(A[:, :, k], fd, rtol=1e-6, atol=1e-9)
