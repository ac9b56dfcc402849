"""Quasi-static pusher-slider forward simulator (ellipsoidal limit surface, round pusher), numpy."""

from __future__ import annotations

import numpy as np

from tasks.pushing.limit_surface import limit_surface_twist, point_mobility
from toolkit.errors import DataError


def _closest_on_box(q: np.ndarray, hx: float, hy: float) -> tuple[np.ndarray, np.ndarray]:
    """Closest boundary point of the box to q and the signed distance (negative inside)."""
    p = np.stack([np.clip(q[:, 0], -hx, hx), np.clip(q[:, 1], -hy, hy)], axis=1)
    d = np.linalg.norm(q - p, axis=1)
    inside = d < 1e-12
    if np.any(inside):
        qi = q[inside]
        depth = np.stack([hx - np.abs(qi[:, 0]), hy - np.abs(qi[:, 1])], axis=1)
        k = np.argmin(depth, axis=1)
        pi = qi.copy()
        pi[k == 0, 0] = np.sign(qi[k == 0, 0] + 1e-300) * hx
        pi[k == 1, 1] = np.sign(qi[k == 1, 1] + 1e-300) * hy
        p[inside] = pi
        d[inside] = -np.min(depth, axis=1)
    return p, d


def simulate_quasi_static(
    pusher_xy: np.ndarray,
    pose0: np.ndarray,
    half_x: float,
    half_y: float,
    c: float,
    mu_pusher: float,
    pusher_radius: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Move a slider by a prescribed round-pusher path, quasi-statically.

    The slider's twist follows the ellipsoidal limit surface, v = L J^T f with
    L = diag(1, 1, 1/c^2); the contact is the foot of the perpendicular from the pusher centre
    to the slider boundary (so a round pusher rolls along the face as the slider turns);
    the force sticks inside the friction cone of `mu_pusher` and slides on its edge otherwise.
    Motion is by displacement, so the result does not depend on the time step (only on the
    resolution of the path). Several pushes are simulated at once.

    Args:
        pusher_xy: Pusher centre positions in the world, shape (T, 2) or (P, T, 2) [m].
        pose0: Initial slider pose (x, y, theta), shape (3,) or (P, 3) [m, m, rad].
        half_x: Slider half length [m].
        half_y: Slider half width [m].
        c: Limit-surface ratio m_max / f_max [m].
        mu_pusher: Pusher-slider friction coefficient [-].
        pusher_radius: Pusher radius [m].

    Returns:
        poses: Slider poses at the T path points, shape (T, 3) or (P, T, 3).
        contact: Whether the pusher moved the slider on the step ending at each point,
            shape (T,) or (P, T) (False at the first point).

    Raises:
        DataError: On wrong shapes, non-finite inputs or non-positive parameters.
    """
    path, pose, single = _check_inputs(pusher_xy, pose0, half_x, half_y, c, mu_pusher,
                                       pusher_radius)  # fmt: skip
    n_push, n_t = path.shape[:2]
    poses = np.empty((n_push, n_t, 3))
    contact = np.zeros((n_push, n_t), dtype=bool)
    poses[:, 0] = pose
    for k in range(n_t - 1):
        pose, act = _step(pose, path[:, k], path[:, k + 1], (half_x, half_y), c, mu_pusher,
                          pusher_radius)  # fmt: skip
        poses[:, k + 1] = pose
        contact[act, k + 1] = True
    if single:
        return poses[0], contact[0]
    return poses, contact


def _check_inputs(pusher_xy, pose0, half_x, half_y, c, mu_pusher, pusher_radius):
    """Paths (P, T, 2), initial poses (P, 3) and whether a single push was given."""
    path = np.asarray(pusher_xy, dtype=float)
    single = path.ndim == 2
    if single:
        path = path[None]
    pose = np.array(pose0, dtype=float).reshape(-1, 3)
    if path.ndim != 3 or path.shape[2] != 2 or pose.shape[0] != path.shape[0]:
        raise DataError(
            f"pusher path must be (T, 2) or (P, T, 2) with one pose per push, "
            f"got {np.shape(pusher_xy)} and {np.shape(pose0)}"
        )
    if not (np.all(np.isfinite(path)) and np.all(np.isfinite(pose))):
        raise DataError("pusher path and initial pose must be finite")
    if min(half_x, half_y, c, mu_pusher) <= 0 or pusher_radius < 0:
        raise DataError("half sizes, c and mu must be positive and the radius non-negative")
    return path, pose, single


def _contact(q: np.ndarray, hx: float, hy: float):
    """Closest box point p, signed distance, unit normal n from q towards p, tangent t."""
    p, dist = _closest_on_box(q, hx, hy)
    dn = p - q
    norm = np.linalg.norm(dn, axis=1, keepdims=True)
    n = np.where(norm > 1e-12, dn / np.maximum(norm, 1e-300), 0.0)
    inside = dist < 0
    if np.any(inside):  # centre inside the box: push out through the nearest face
        n[inside] = -_face_normal(p[inside], hx, hy)
    return p, dist, n, np.stack([-n[:, 1], n[:, 0]], axis=1)


def _step(pose, a_xy, b_xy, half, c, mu, radius):
    """Move the slider poses (P, 3) as the pusher goes from a_xy to b_xy (P, 2) [m]."""
    cth, sth = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    rot_t = np.stack([np.stack([cth, sth], 1), np.stack([-sth, cth], 1)], 1)  # R^T
    q = np.einsum("pij,pj->pi", rot_t, a_xy - pose[:, :2])
    delta = np.einsum("pij,pj->pi", rot_t, b_xy - a_xy)
    p, dist, n, t = _contact(q, *half)
    gap = dist - radius
    advance = np.einsum("pi,pi->p", n, delta) - gap
    act = advance > 0
    if not np.any(act):
        return pose, act
    pa, na, ta = p[act], n[act], t[act]
    disp = delta[act] - gap[act, None] * na  # displacement of the slider point at p
    a = point_mobility(pa, c)
    f = np.linalg.solve(a, disp[..., None])[..., 0]
    fn = np.einsum("pi,pi->p", f, na)
    ft = np.einsum("pi,pi->p", f, ta)
    slide = np.abs(ft) > mu * fn
    if np.any(slide):  # on the cone's edge, scaled to the same advance along the normal
        g = na[slide] + (np.sign(ft[slide]) * mu)[:, None] * ta[slide]
        ag = np.einsum("pij,pj->pi", a[slide], g)
        lam = advance[act][slide] / np.einsum("pi,pi->p", na[slide], ag)
        f[slide] = lam[:, None] * g
    tw = limit_surface_twist(pa, f, c)
    th_mid = pose[act, 2] + 0.5 * tw[:, 2]
    cm, sm = np.cos(th_mid), np.sin(th_mid)
    new = pose.copy()
    new[act, 0] += cm * tw[:, 0] - sm * tw[:, 1]
    new[act, 1] += sm * tw[:, 0] + cm * tw[:, 1]
    new[act, 2] += tw[:, 2]
    return new, act


def _face_normal(p: np.ndarray, hx: float, hy: float) -> np.ndarray:
    """Outward normal of the box face that boundary points p lie on."""
    on_x = np.isclose(np.abs(p[:, 0]), hx)
    nrm = np.zeros_like(p)
    nrm[on_x, 0] = np.sign(p[on_x, 0])
    nrm[~on_x, 1] = np.sign(p[~on_x, 1])
    return nrm
