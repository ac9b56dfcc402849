"""Checks of a belt layout before planning (model, reach) and the phases' durations."""

from __future__ import annotations

from tasks.belt_drive.keypoints import KeypointBelt
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.path_guess import phase_lengths
from tasks.belt_drive.scenarios import Scenario
from tasks.belt_drive.tuning import DURATIONS, F_MAX, V_GUESS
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
