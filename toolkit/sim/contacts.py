"""Contact and distance queries on a MuJoCo state: contact between two geoms, forces, gaps."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np


def contact_index(data: mujoco.MjData, geom1: int, geom2: int) -> int:
    """Index in ``data.contact`` of the first contact between two geoms (-1 if none).

    Args:
        data: The MuJoCo data after a forward pass or step.
        geom1: Id of one geom.
        geom2: Id of the other (the order does not matter).
    """
    if not data.ncon:
        return -1
    g1, g2 = data.contact.geom1, data.contact.geom2
    hit = ((g1 == geom1) & (g2 == geom2)) | ((g1 == geom2) & (g2 == geom1))
    idx = np.flatnonzero(hit)
    return int(idx[0]) if idx.size else -1


def contact_force(model: mujoco.MjModel, data: mujoco.MjData, index: int) -> np.ndarray:
    """Force and torque of a contact in its own frame, (normal, tangent 1, tangent 2, ...) [N].

    Returns zeros (6,) for ``index < 0`` (no contact).
    """
    f = np.zeros(6)
    if index >= 0:
        mujoco.mj_contactForce(model, data, index, f)
    return f


def world_force(data: mujoco.MjData, index: int, force: np.ndarray, by_geom: int) -> np.ndarray:
    """Force (3,) [N] in the world that geom ``by_geom`` exerts on the other geom of a contact.

    Args:
        data: The MuJoCo data.
        index: The contact's index in ``data.contact`` (>= 0).
        force: Its force in the contact frame, from :func:`contact_force`.
        by_geom: One of the contact's two geoms.
    """
    con = data.contact[index]
    frame = con.frame.reshape(3, 3)
    sign = 1.0 if con.geom1 == by_geom else -1.0
    return sign * frame.T @ np.asarray(force[:3], dtype=float)


def min_distance(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    geom: int,
    others: Sequence[int],
    distmax: float = 1.0,
) -> float:
    """Smallest signed distance [m] between one geom and others (negative: penetration).

    Distances beyond ``distmax`` [m] are reported as ``distmax``; +inf without others.
    """
    best = np.inf
    fromto = np.zeros(6)
    for g in others:
        best = min(best, float(mujoco.mj_geomDistance(model, data, geom, g, distmax, fromto)))
    return best


def normal_force(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> float:
    """Sum of the normal forces [N] of all contacts that involve a geom (0 without contact)."""
    if not data.ncon:
        return 0.0
    total = 0.0
    for i in np.flatnonzero((data.contact.geom1 == geom) | (data.contact.geom2 == geom)):
        total += float(contact_force(model, data, int(i))[0])
    return total
