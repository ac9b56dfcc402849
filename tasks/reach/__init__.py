"""The reach task: a planar 3-link arm from A to B around boxes with minimum joint-torque effort."""

from tasks.reach.model import ReachModel, load_model
from tasks.reach.problem import build, build_with_guess
from tasks.reach.scenarios import FORMULATIONS, SCENARIOS, Scenario
from tasks.reach.solve import plan
from tasks.reach.validate import validate

__all__ = [
    "FORMULATIONS",
    "SCENARIOS",
    "ReachModel",
    "Scenario",
    "build",
    "build_with_guess",
    "load_model",
    "plan",
    "validate",
]
