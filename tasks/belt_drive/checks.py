"""Checks of a belt layout before planning (model, reach, carry) and the phases' durations."""

from __future__ import annotations

import math

from tasks.belt_drive.keypoints import KeypointBelt
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.path_guess import phase_lengths
from tasks.belt_drive.scenarios import Scenario
from tasks.belt_drive.tuning import DURATIONS, F_MAX, STRAND_MARGIN, V_GUESS
from toolkit.errors import InfeasibleError, ProblemError


def phase_durations(model: BeltModel, belt: KeypointBelt) -> tuple[float, float]:
    """Durations [s] of phases "over" and "wrap": the geometric hand path at V_GUESS on average.

    Never shorter than the DURATIONS the nominal layout was tuned with.
    """
    lengths = phase_lengths(model, belt)
    return tuple(max(d, ell / V_GUESS) for d, ell in zip(DURATIONS, lengths, strict=True))


def check_model(scenario: Scenario, model: BeltModel) -> None:
    """Raise ProblemError unless ``model`` was loaded for ``scenario``."""
    if not isinstance(model, BeltModel) or model.scenario != scenario:
        raise ProblemError(
            f"belt_drive: the model was not loaded for scenario {getattr(scenario, 'name', '?')!r}"
            " (use load_model(scenario))"
        )


def check_reach(model: BeltModel) -> None:
    """Raise InfeasibleError if the belt is too short to go round both pulleys at all.

    Raises:
        InfeasibleError: The open-belt length at the retracted centre distance exceeds the
            identified belt length stretched by F_MAX.
    """
    params, dist = model.keypoints, model.center_distance
    need = model.taut_length(dist)
    have = params.belt_length * (1.0 + F_MAX / params.axial_stiffness)
    if need > have:
        raise InfeasibleError(
            f"layout {model.scenario.name!r}: a belt round both pulleys at centre distance "
            f"{dist:.3f} m needs {need:.3f} m, the belt is "
            f"{params.belt_length:.3f} m ({have:.3f} m at {F_MAX} N): pulleys too far apart"
        )


def carry_margin(model: BeltModel, belt: KeypointBelt) -> float:
    """Belt [m] the long side has to spare while the grasped strand is carried over pulley 2.

    An estimate of the routing's tightest moment: the hands hold the grasped strand taut
    across the line of centres with its middle just beyond pulley 2's flange (STRAND_MARGIN
    out), and the long side runs from both hands round pulley 1's back; in the table plane,
    ``L_long - (2 hypot(u, L_strand / 2) + pi (r1 + r_v))`` with u the middle's distance from
    pulley 1. Layouts below 0 did not route in the benchmark (nor some just above it).
    """
    p1, p2 = model.pulleys
    rv = model.vertex_radius
    strand = float(belt.segment_length[belt.hand_b :].sum())
    long_side = float(belt.segment_length[: belt.hand_b].sum())
    u = model.center_distance + p2.flange_radius + rv + STRAND_MARGIN
    return long_side - (2.0 * math.hypot(u, 0.5 * strand) + math.pi * (p1.radius + rv))


def check_carry(model: BeltModel, belt: KeypointBelt) -> None:
    """Raise InfeasibleError if the belt is too short to be carried over pulley 2 at all.

    Raises:
        InfeasibleError: :func:`carry_margin` is negative; the message names the belt length
            that would leave the long side enough (about).
    """
    margin = carry_margin(model, belt)
    if margin < 0:
        have = model.keypoints.belt_length
        raise InfeasibleError(
            f"layout {model.scenario.name!r}: carrying the belt over pulley 2 (grasped strand "
            f"{belt.segment_length[belt.hand_b :].sum():.3f} m) needs {-margin:.3f} m more "
            f"belt than the {have:.3f} m one: a belt of about {have - margin:.3f} m, or "
            "pulley 2 nearer or smaller"
        )
