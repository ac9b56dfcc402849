"""The belt_drive task: route a belt over a second pulley with two hands (see toolkit.task)."""

from tasks.belt_drive.model import BeltModel, load_model
from tasks.belt_drive.problem import build, plan
from tasks.belt_drive.scenarios import SCENARIOS, Scenario
from tasks.belt_drive.validate import validate

__all__ = ["SCENARIOS", "BeltModel", "Scenario", "build", "load_model", "plan", "validate"]
