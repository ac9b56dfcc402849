"""The ellipsoidal limit surface of a slider, one definition for numpy and casadi."""

from __future__ import annotations

import casadi as ca
import numpy as np


def twist_components(px, py, fx, fy, c):
    """Slider twist (vx, vy, omega) = L J^T f for a force f at contact point p, up to scale.

    The ellipsoidal limit surface H(w) = fx^2 + fy^2 + (m / c)^2 of the wrench
    w = (fx, fy, m), m = p x f, gives the twist along its gradient, L = diag(1, 1, 1 / c^2).
    Written with arithmetic only, so that numpy arrays and casadi expressions both work.

    Args:
        px: Contact point x in the slider frame [m].
        py: Contact point y in the slider frame [m].
        fx: Force x on the slider in the slider frame [N].
        fy: Force y on the slider in the slider frame [N].
        c: Limit-surface ratio m_max / f_max [m].

    Returns:
        (vx, vy, omega) in the slider frame, in the type of the inputs.
    """
    moment = px * fy - py * fx
    return fx, fy, moment / c**2


def limit_surface_twist(p: np.ndarray, f: np.ndarray, c: float | np.ndarray) -> np.ndarray:
    """Numpy form of :func:`twist_components` on stacked points and forces.

    Args:
        p: Contact points in the slider frame, shape (..., 2) [m].
        f: Forces on the slider in the slider frame, shape (..., 2) [N].
        c: Limit-surface ratio m_max / f_max [m].

    Returns:
        (vx, vy, omega) in the slider frame, shape (..., 3), up to a positive scale.
    """
    return np.stack(twist_components(p[..., 0], p[..., 1], f[..., 0], f[..., 1], c), axis=-1)


def limit_surface_twist_sx(p, f, c) -> ca.SX:
    """Casadi form of :func:`twist_components`: p, f are (2, 1) expressions, c a number [m]."""
    return ca.vertcat(*twist_components(p[0], p[1], f[0], f[1], c))


def point_velocity(p: np.ndarray, twist: np.ndarray) -> np.ndarray:
    """Velocity (..., 2) of slider points p (..., 2) [m] under twists (vx, vy, omega) (..., 3)."""
    return np.stack(
        [twist[..., 0] - twist[..., 2] * p[..., 1], twist[..., 1] + twist[..., 2] * p[..., 0]],
        axis=-1,
    )


def point_mobility(p: np.ndarray, c: float) -> np.ndarray:
    """Matrices A (..., 2, 2): velocity of the contact point p = A f for a force f at p.

    A = J L J^T of the limit surface (columns: the point velocity of unit forces along x, y).

    Args:
        p: Contact points in the slider frame, shape (..., 2) [m].
        c: Limit-surface ratio [m].
    """
    p = np.asarray(p, dtype=float)
    cols = []
    for e in np.eye(2):
        f = np.broadcast_to(e, p.shape)
        cols.append(point_velocity(p, limit_surface_twist(p, f, c)))
    return np.stack(cols, axis=-1)
