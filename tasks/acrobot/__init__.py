"""The acrobot task: swing-up of two links with a motor at the elbow only (see tasks.pendulum)."""

from tasks.acrobot.model import AcrobotModel, load_model
from tasks.acrobot.problem import build, dynamics, plan
from tasks.acrobot.scenarios import SCENARIOS, Scenario
from tasks.acrobot.validate import validate

__all__ = [
    "SCENARIOS",
    "AcrobotModel",
    "Scenario",
    "build",
    "dynamics",
    "load_model",
    "plan",
    "validate",
]
