"""Where the hands hold the belt: hand size, grasp offsets and the grasped strand's length."""

from __future__ import annotations

import numpy as np

from tasks.belt_drive.tuning import CHORD_POINTS, HAND_MARGIN, PULL_BACK

#: Radius of the mocap hand spheres [m] (the generated scene's, :mod:`tasks.belt_drive.scene`).
HAND_RADIUS = 0.008
#: Hand a holds vertex GRASP_OFFSET, hand b vertex n - GRASP_OFFSET (the smallest of these
#: whose grasped strand reaches round pulley 2,
#: :func:`tasks.belt_drive.keypoints.grasp_offset`): the shorter the grasped
#: strand, the more belt the long side has to reach round pulley 1 while it is carried.
GRASP_OFFSETS = tuple(range(5, 16))
GRASP_OFFSET = GRASP_OFFSETS[0]
#: Lateral clearance of a hand to pulley 2's flange at the release [m] (hand margin included).
RELEASE_REACH = 0.011


def hand_spread(flange_radius: float, hand_radius: float, rv: float) -> float:
    """Each hand's distance [m] from pulley 2's line of centres at the release (a guess).

    Args:
        flange_radius: Pulley 2's flange radius [m].
        hand_radius: Radius of a hand [m].
        rv: Belt vertex radius [m].
    """
    return flange_radius + hand_radius + RELEASE_REACH - rv


def release_strand(r2: float, flange_radius: float, hand_radius: float, rv: float) -> float:
    """Shortest grasped strand [m] whose two chords reach round pulley 2 from the hands.

    At the release the hands stand beside pulley 2, clear of its flange by HAND_MARGIN and no
    farther out than PULL_BACK beyond its axis, and the strand's middle keypoint lies on the
    line of centres beyond the axis; the chords' CHORD_POINTS keep out of the core (inflated by
    the vertex radius R = r2 + r_v). A point at share f of a chord, hand H to middle (m, 0),
    is out of the core for ``m >= (sqrt(R^2 - ((1 - f) H_w)^2) - (1 - f) H_u) / f``; the strand
    is twice the chord to the nearest such middle (never nearer than R).

    Args:
        r2: Radius of pulley 2 [m].
        flange_radius: Its flange radius [m].
        hand_radius: Radius of a hand [m].
        rv: Belt vertex radius [m].
    """
    R = r2 + rv
    rho = flange_radius + hand_radius + HAND_MARGIN
    hu = min(PULL_BACK, rho)
    hw = float(np.sqrt(rho**2 - hu**2))
    m = R
    for f in CHORD_POINTS:
        a, b = (1 - f) * hu, (1 - f) * hw
        if b < R:
            m = max(m, (float(np.sqrt(R**2 - b**2)) - a) / f)
    return 2.0 * float(np.hypot(m - hu, hw))


def strand_need(r2: float, flange_radius: float, hand_radius: float, rv: float) -> float:
    """Length [m] the grasped strand needs at the release.

    See :func:`tasks.belt_drive.keypoints.grasp_offset`.

    Args:
        r2: Radius of pulley 2 [m].
        flange_radius: Its flange radius [m].
        hand_radius: Radius of a hand [m].
        rv: Belt vertex radius [m].
    """
    return max(
        2.0 * float(np.hypot(hand_spread(flange_radius, hand_radius, rv), r2 + rv)),
        release_strand(r2, flange_radius, hand_radius, rv),
    )


def pick_offset(n: int, spacing: float, need: float) -> int | None:
    """The grasp offset for a strand ``need`` [m] long on n vertices ``spacing`` [m] apart.

    The smallest of GRASP_OFFSETS that fits the belt (k < n / 4) and whose strand of 2k edges
    is that long, else the largest that fits; None when none fits.
    """
    fits = [k for k in GRASP_OFFSETS if 0 < k < n // 4]
    if not fits:
        return None
    return next((k for k in fits if 2 * k * spacing >= need), fits[-1])
