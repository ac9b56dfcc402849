"""The default belt of a layout: the tensioner at mid-travel, or longer if the carry needs it."""

from __future__ import annotations

import math
from dataclasses import replace

from tasks.belt_drive.keypoints import GRASP_OFFSETS, pick_offset, strand_need
from tasks.belt_drive.scenarios import NOMINAL, TARGET_SPACING, VERTEX_MULTIPLE, open_belt_length
from tasks.belt_drive.scene import HAND_RADIUS
from tasks.belt_drive.tuning import CARRY_MIN, CARRY_ROOM, STRAND_MARGIN

#: The identified keypoint belt is this much longer than the generated belt's rest length
#: (the stretch test's settled length: 1.0041-1.0044 on the benchmark's 10 layouts, seed 0).
IDENTIFIED_STRETCH = 1.0042


def carry_margin_m(distance: float, r1: float, r2: float, long_side: float, strand: float) -> float:
    """Belt [m] the long side has to spare while the grasped strand is carried over pulley 2.

    The routing's tightest moment (:func:`tasks.belt_drive.checks.carry_margin`): the hands
    hold the grasped strand taut across the line of centres, its middle STRAND_MARGIN beyond
    pulley 2's flange, and the long side runs from both hands round pulley 1's back:
    ``L_long - (2 hypot(u, L_strand / 2) + pi (r1 + r_v))``, u the middle's distance from
    pulley 1.

    Args:
        distance: Centre distance with the tensioner retracted [m].
        r1: Radius of pulley 1 [m].
        r2: Radius of pulley 2 [m].
        long_side: Rest length of the long side (hand a round pulley 1 to hand b) [m].
        strand: Rest length of the grasped strand (hand a round pulley 2 to hand b) [m].
    """
    rv, fe = NOMINAL.vertex_radius, NOMINAL.flange_extra
    u = distance + r2 + fe + rv + STRAND_MARGIN
    return long_side - (2.0 * math.hypot(u, 0.5 * strand) + math.pi * (r1 + rv))


def _strand_edges(n: int, spacing: float, r2: float) -> int:
    """Edges 2k of the grasped strand (:func:`tasks.belt_drive.keypoints.grasp_offset`)."""
    rv, fe = NOMINAL.vertex_radius, NOMINAL.flange_extra
    k = pick_offset(n, spacing, strand_need(r2, r2 + fe, HAND_RADIUS, rv))
    return 2 * (GRASP_OFFSETS[0] if k is None else k)


def belt_carry_margin(x2: float, y2: float, r1: float, r2: float, length: float) -> float:
    """:func:`carry_margin_m` of a generated belt of ``length`` [m] on a layout [m].

    The belt's vertex count and grasp offset as :func:`tasks.belt_drive.scenarios.layout` and
    :func:`tasks.belt_drive.keypoints.grasp_offset` choose them (the grasp from the rest
    spacing), the lengths on the identified belt's (IDENTIFIED_STRETCH: the planner's check
    agrees within ~0.5 mm).
    """
    n = VERTEX_MULTIPLE * max(2, int(length / TARGET_SPACING / VERTEX_MULTIPLE))
    ident = IDENTIFIED_STRETCH * length
    strand = ident * _strand_edges(n, length / n, r2) / n  # the grasp from the rest spacing
    return carry_margin_m(math.hypot(x2, y2), r1, r2, ident - strand, strand)


def default_belt_length(x2: float, y2: float, r1: float, r2: float) -> float:
    """The belt a user would buy for a drive [m].

    Taut round both pulleys with the tensioner at mid-travel, unless that belt can hardly be
    carried over pulley 2 (:func:`belt_carry_margin` < CARRY_MIN: a large pulley 2, whose
    two-hand carry needs more belt): then the belt that leaves CARRY_ROOM to spare, at most
    the longest the tensioner can take up (the tensioner seats it farther out than mid-travel).
    """
    base = replace(NOMINAL, x2=x2, y2=y2, r1=r1, r2=r2)
    rv, dist = base.vertex_radius, base.center_distance
    mid = length = open_belt_length(dist + 0.5 * base.tensioner_travel, r1 + rv, r2 + rv)
    longest = open_belt_length(dist + base.tensioner_travel, r1 + rv, r2 + rv)
    if belt_carry_margin(x2, y2, r1, r2, length) >= CARRY_MIN:
        return length
    for _ in range(20):  # the strand's edges change in steps: a few rounds
        short = CARRY_ROOM - belt_carry_margin(x2, y2, r1, r2, length)
        if short <= 0 or length >= longest:
            break
        length = min(longest, length + short + 1e-4)
    # a step can overshoot where the vertex count jumps: back off by 1 mm while the room lasts
    while length - 1e-3 > mid and belt_carry_margin(x2, y2, r1, r2, length - 1e-3) >= CARRY_ROOM:
        length -= 1e-3
    return length
