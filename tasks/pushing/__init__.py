"""Planar pushing: a pusher-slider planned around obstacles and checked in MuJoCo.

The task contract (:mod:`toolkit.task`): :class:`Scenario`, :data:`SCENARIOS`,
:func:`load_model`, :func:`build`, :func:`plan`, :func:`validate`; plus the pieces the
runners and benchmarks use.
"""

from tasks.pushing.calibration import Calibration, calibrate
from tasks.pushing.closed_loop import ClosedLoopOptions, PushMPC, run_closed_loop
from tasks.pushing.geometry import FACES, face, square, squares
from tasks.pushing.model import PushingScene, SliderParams, load_model
from tasks.pushing.problem import build, build_problem, solve_options
from tasks.pushing.reference import PushReference, pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.scenarios import SCENARIOS, Scenario, random_tasks, scenario
from tasks.pushing.solve import plan, plan_with
from tasks.pushing.validate import clearance, run_validation, validate

__all__ = [
    "Scenario",
    "SCENARIOS",
    "load_model",
    "build",
    "plan",
    "validate",
    "FACES",
    "Calibration",
    "ClosedLoopOptions",
    "PushMPC",
    "PushReference",
    "PushingScene",
    "SliderParams",
    "build_problem",
    "calibrate",
    "clearance",
    "face",
    "plan_with",
    "pusher_reference",
    "random_tasks",
    "replay",
    "run_closed_loop",
    "run_validation",
    "scenario",
    "solve_options",
    "square",
    "squares",
]
