"""Path rows of the routing phases: hands, the grasped strand, the belt's chords, the release."""

from __future__ import annotations

import casadi as ca
import numpy as np

from tasks.belt_drive.geometry import belt_pulley_gap, flange_gap, rounded_cylinder_gap
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.path_guess import Frame
from tasks.belt_drive.tuning import (
    CHORD_POINTS,
    HAND_EXPONENT,
    HAND_MARGIN,
    HAND_Z_MAX,
    HANG_SPACINGS,
    MIDDLE_SAMPLES,
    PULL_BACK,
    RELEASE_SPREAD,
    RELEASE_Z,
    STRAND_MARGIN,
    V_MAX,
)


def chords(ph, model: BeltModel, var) -> None:
    """The long side's segments do not cut through a pulley: their midpoints keep out of both.

    A keypoint segment is a straight chord of the belt; round a pulley smaller than the
    segments, a chord between keypoints on either side would pass through it and the keypoint
    belt would need less length than the real one (its hand path then stretches the MuJoCo
    belt: 11 % on the r1 = 0.04, r2 = 0.03 layout without these rows). Not used once the
    belt is taut round a pulley: a keypoint polygon bends only at keypoints touching a pulley,
    and one whose chords keep out of it cannot turn round it. (Rows against pulley 1 only
    routed fewer benchmark layouts: 0 of the first 7 against 2 of 10.)

    Args:
        ph: The phase.
        model: The belt model.
        var: The problem's variables (``pos(j)``, ``belt``).
    """
    belt = var.belt
    rows = []
    for s in range(belt.hand_b):
        mid = 0.5 * (var.pos(s) + var.pos(s + 1))
        rows += [belt_pulley_gap(mid, model, pulley) for pulley in model.pulleys]
    ph.constraint(ca.vertcat(*rows), 0.0, np.inf)


def hands(ph, model: BeltModel, var) -> None:
    """Hands: clear of both pulleys by HAND_MARGIN, above the table, speed-limited.

    Over pulley 2 a hand keeps the belt hanging from it clear too: its obstacle reaches
    HANG_SPACINGS belt spacings (and a vertex radius) above the flange, not only a hand radius.
    The off-axis layout's plan carried hand a over pulley 2's axis 17 mm above the flange; the
    belt next to the grasp lay on the flange in MuJoCo and stayed there, and the tensioner
    then pulled the belt off pulley 2 (wrap 323 / 0 deg).
    """
    infl = model.hand_radius + HAND_MARGIN
    hang = HAND_MARGIN + model.vertex_radius + HANG_SPACINGS * model.spacing
    for q, pulley in enumerate(model.pulleys):
        for h in (var.hand_a, var.hand_b):
            # exponent 12 contains the pulley inflated by R + margin, rim included
            a, c = pulley.flange_radius + infl, pulley.flange_top + max(infl, hang * q)
            gh = rounded_cylinder_gap(h, pulley.center, a, c, model.table_z, n=HAND_EXPONENT)
            ph.constraint(gh, 0.0, np.inf)
    z = ca.vertcat(var.hand_a[2], var.hand_b[2]) - model.table_z
    ph.constraint(z, model.vertex_radius, HAND_Z_MAX)
    ph.constraint(ca.vertcat(ca.sumsqr(var.vel_a), ca.sumsqr(var.vel_b)), 0.0, V_MAX**2)


def strand(ph, name: str, model: BeltModel, var) -> None:
    """The grasped strand: chords out of pulley 2's core, its middle over (or by) the flange."""
    pulley2 = model.pulleys[1]
    pm = var.pos(var.belt.middle)
    for end in (var.hand_a, var.hand_b):
        for f in CHORD_POINTS:
            pt = (1 - f) * end + f * pm
            ph.constraint(belt_pulley_gap(pt, model, pulley2), 0.0, np.inf)
    # the middle at the node and on its straight way from the previous one (implicit Euler:
    # pm_k = pm_{k-1} + step * v_k): on a coarse grid it would cut the flange's rim between nodes
    i = var.belt.free.index(var.belt.middle)
    step = ph.T / ph.N
    pts = [pm] + [pm - f * step * var.v[3 * i : 3 * i + 3] for f in MIDDLE_SAMPLES]
    if name == "over":
        rv = model.vertex_radius
        a, c = pulley2.flange_radius + rv, pulley2.flange_top + rv
        gap = [rounded_cylinder_gap(p, pulley2.center, a, c, model.table_z) for p in pts]
        ph.constraint(ca.vertcat(*gap), STRAND_MARGIN, np.inf)
        # subtask 1 carries the strand over pulley 2: at the end of "over" (the only node where
        # mid_x_min > 0) both hands are above its flange, not round it on the table
        top = c + STRAND_MARGIN
        z = ca.vertcat(var.hand_a[2], var.hand_b[2]) - model.table_z
        ph.constraint(z - top * (var.mid_x_min > 0), 0.0, np.inf)
    else:  # lowered beyond the flange: the strand's middle keeps out of it
        ph.constraint(ca.vertcat(*[flange_gap(p, model, pulley2) for p in pts]), 0.0, np.inf)
    fr = Frame(model)
    ph.constraint(ca.dot(pm[:2] - fr.origin, fr.eu) - var.mid_x_min, 0.0, np.inf)


def release(ph, model: BeltModel, var) -> None:
    """Subtask 2's goal at the release (signal ``release`` = 1 at the last node of "wrap").

    The hands at rest on either side of pulley 2, low, not beyond its axis; the strand's middle
    beyond the axis, low. Written ``expr <= bound + BIG (1 - release)`` so the constraints hold
    only at the release and their Jacobian rows never vanish.
    """
    pulley2, z0 = model.pulleys[1], model.table_z
    fr, c2 = Frame(model), pulley2.center
    ha, hb, pm = var.hand_a, var.hand_b, var.pos(var.belt.middle)
    off = 1.0 - var.release

    def u(p):  # along the line of centres from pulley 2's axis
        return ca.dot(p[:2] - c2, fr.eu)

    def w(p):  # across it
        return ca.dot(p[:2] - c2, fr.ew)

    vel = ca.vertcat(var.vel_a, var.vel_b)
    ph.constraint(ca.vertcat(vel - V_MAX * off, vel + V_MAX * off), [-np.inf] * 6 + [0] * 6,
                  [0] * 6 + [np.inf] * 6)  # fmt: skip
    upper = ca.vertcat(ha[2] - z0, hb[2] - z0, u(ha), u(hb), pm[2] - z0, -u(pm))
    bound = [RELEASE_Z, RELEASE_Z, PULL_BACK, PULL_BACK, pulley2.core_top, -pulley2.radius]
    ph.constraint(upper - ca.DM(bound) - HAND_Z_MAX * off, -np.inf, 0.0)
    ph.constraint(ca.vertcat(w(ha), -w(hb)) + HAND_Z_MAX * off, RELEASE_SPREAD, np.inf)
