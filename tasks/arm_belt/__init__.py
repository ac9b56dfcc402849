"""Two Franka Pandas route the belt: its hand paths tracked in joint space, run in MuJoCo.

The task contract (:mod:`toolkit.task`): :class:`Scenario`, :data:`SCENARIOS`,
:func:`load_model`, :func:`build`, :func:`plan`, :func:`validate`; plus :func:`scenario` (a
scenario from a layout's numbers), :func:`random_scenarios` (the belt benchmark's layouts),
:func:`execute` (the MuJoCo run with its recording) and :func:`check_reach`.
"""

from tasks.arm_belt.model import ArmBeltModel, load_model
from tasks.arm_belt.scenarios import SCENARIOS, Scenario, random_scenarios, scenario
from tasks.arm_belt.solve import build, check_reach, plan
from tasks.arm_belt.validate import execute, validate

__all__ = [
    "SCENARIOS",
    "ArmBeltModel",
    "Scenario",
    "build",
    "check_reach",
    "execute",
    "load_model",
    "plan",
    "random_scenarios",
    "scenario",
    "validate",
]
