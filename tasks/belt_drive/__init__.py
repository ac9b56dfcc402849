"""The belt_drive task: route a belt over a second pulley with two hands (see toolkit.task).

Beyond the contract: :class:`RoutingStage` and :func:`build_stage` (the routing problem with
other settings than :func:`build`'s), :func:`layout` (a layout from its numbers) and
:func:`default_belt_length` (the belt a layout gets by default) [m].
"""

from tasks.belt_drive.model import BeltModel, load_model
from tasks.belt_drive.problem import RoutingStage, build, build_stage
from tasks.belt_drive.scenarios import SCENARIOS, Scenario, default_belt_length, layout
from tasks.belt_drive.solve import plan
from tasks.belt_drive.validate import validate

__all__ = [
    "SCENARIOS",
    "BeltModel",
    "RoutingStage",
    "Scenario",
    "build",
    "build_stage",
    "default_belt_length",
    "layout",
    "load_model",
    "plan",
    "validate",
]
