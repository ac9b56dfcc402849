"""Pulley geometry for the planner (smooth gaps) and its Coal check (hand clearance audit)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from tasks.belt_drive.model import BeltModel, Pulley
from toolkit.geometry.audit import ClearanceReport, PoseTrack, audit_tracks
from toolkit.geometry.shapes import Obstacle, cylinder, sphere


def rounded_cylinder_gap(p, center_xy, a: float, c: float, base_z: float, n: int = 4):
    """Approximate distance [m] of a point outside the shape (rho/a)^n + ((z - base_z)/c)^n <= 1.

    A smooth stand-in for a pulley's cylinder of radius a and height c standing on the table at
    height ``base_z``: ``a * (((rho/a)^n + (z/c)^n)^(1/n) - 1)`` (n even), >= 0 outside, exact on
    the table plane; a larger n hugs the cylinder's rim more closely.
    """
    dx, dy = p[0] - center_xy[0], p[1] - center_xy[1]
    r2 = (dx**2 + dy**2) / a**2
    z = (p[2] - base_z) / c
    return a * ((r2 ** (n // 2) + z**n + 1e-12) ** (1.0 / n) - 1.0)


def belt_pulley_gap(p, model: BeltModel, pulley: Pulley, center=None):
    """Gap [m] of a belt keypoint to a pulley's core, rounded up to the flange's top (planner).

    Args:
        p: Keypoint position (3,) [m] (SX or numbers).
        model: The belt model (vertex radius, table).
        pulley: The pulley.
        center: The axis position in the table plane [m] (default the pulley's; may be SX).
    """
    rv = model.vertex_radius
    c = pulley.center if center is None else center
    return rounded_cylinder_gap(p, c, pulley.radius + rv, pulley.flange_top + rv, model.table_z)


def flange_gap(p, model: BeltModel, pulley: Pulley):
    """Approximate distance [m] of a belt keypoint from a pulley's flange (an ellipsoid)."""
    rv = model.vertex_radius
    a = pulley.flange_radius + rv
    c = 0.5 * pulley.flange_thickness + rv
    zc = model.table_z + pulley.flange_mid
    dx, dy, dz = p[0] - pulley.center[0], p[1] - pulley.center[1], p[2] - zc
    return c * (ca.sqrt((dx**2 + dy**2) / a**2 + dz**2 / c**2 + 1e-12) - 1.0)


def pulley_obstacles(model: BeltModel) -> list[Obstacle]:
    """Coal cylinders of the pulley cores and flanges at their MJCF poses."""
    out = []
    z0 = model.table_z
    for pul in model.pulleys:
        core = cylinder(pul.radius, pul.core_top)
        flange = cylinder(pul.flange_radius, pul.flange_thickness)
        out.append(Obstacle(f"{pul.name}_core", core, np.r_[pul.center, z0 + pul.core_top / 2]))
        out.append(Obstacle(f"{pul.name}_flange", flange, np.r_[pul.center, z0 + pul.flange_mid]))
    return out


def audit_hands(model: BeltModel, times, hands, factor: int = 10) -> ClearanceReport:
    """Clearance of the two hand spheres to the pulleys, sampled ``factor`` x finer than times.

    Args:
        model: The belt model (hand radius, pulleys).
        times: (T,) node times [s].
        hands: (T, 2, 3) hand positions [m].
        factor: Samples per node interval.
    """
    tracks = [
        PoseTrack(name, sphere(model.hand_radius), times=np.asarray(times), positions=hands[:, h])
        for h, name in enumerate(("hand_a", "hand_b"))
    ]
    return audit_tracks(tracks, pulley_obstacles(model), times, factor)
