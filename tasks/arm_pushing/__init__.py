"""A 7-DoF arm pushes: the panda plans the pusher-slider push in joint space and runs it in MuJoCo.

The task contract (:mod:`toolkit.task`): :class:`Scenario`, :data:`SCENARIOS`,
:func:`load_model`, :func:`build`, :func:`plan`, :func:`validate`; plus the pieces the runner
and the benchmark use; :func:`closed_loop_defaults` are the arm's closed-loop settings.
"""

from tasks.arm_pushing.control import closed_loop_defaults
from tasks.arm_pushing.model import ArmPushingModel, build_model, load_model, standing_box
from tasks.arm_pushing.problem import build, build_parts, push_task
from tasks.arm_pushing.scenarios import (
    SCENARIOS,
    Scenario,
    check_reachable,
    random_scenarios,
    scenario,
)
from tasks.arm_pushing.solve import plan
from tasks.arm_pushing.validate import run_validation, validate

__all__ = [
    "Scenario",
    "SCENARIOS",
    "load_model",
    "build",
    "plan",
    "validate",
    "ArmPushingModel",
    "build_model",
    "build_parts",
    "check_reachable",
    "closed_loop_defaults",
    "push_task",
    "random_scenarios",
    "run_validation",
    "scenario",
    "standing_box",
]
