"""Planar pushing: a pusher-slider planned around obstacles and checked in MuJoCo.

The task contract (:mod:`toolkit.task`): :class:`Scenario`, :data:`SCENARIOS`,
:func:`load_model`, :func:`build`, :func:`plan`, :func:`validate`; plus the pieces the
runners and benchmarks use, and the public seam of tasks built on the pusher's contact
model (:mod:`tasks.arm_pushing` imports only the names in ``__all__``):

- scene names: :data:`SLIDER_BODY`, :data:`SLIDER_GEOM`, :data:`SLIDER_JOINTS`,
  :data:`PUSHER_BODY`, :data:`PUSHER_GEOM`, :data:`PUSHER_PAIR`, :data:`TABLE_GEOM`,
  :data:`SUPPORT_PREFIX`; :func:`read_slider_params` reads the slider's physics from a
  compiled MuJoCo model;
- geometry: :func:`face`, :func:`square`, :func:`squares`, :func:`footprint_distance`;
- the problem: :func:`build_problem`, :func:`solve_options`, :func:`plan_with`;
- references and replay: :class:`PushReference`, :func:`pusher_reference`,
  :func:`replay_report`, :class:`SimState`, :class:`Mismatch` (the simulated slider's
  friction and mass against the planner's);
- the closed loop: :class:`ClosedLoopOptions` (parts :class:`ReplanGrid`, :class:`Sensing`,
  :class:`Execution` and the toolkit's ``Replanning``), :func:`closed_loop_defaults`,
  :func:`mpc_solve_options` (the re-plans' solve options; Ipopt's cap alone:
  :data:`REPLAN_IPOPT_CAP`),
  :class:`PushMPC` (its public seams: ``records``, ``reference``, ``reference_t0``,
  ``deadline``, ``options``);
- runner pieces: :class:`ClosedLoopBar`, :func:`add_condition_flags`, :func:`check_conditions`,
  :func:`conditions`, :func:`print_conditions`.
"""

from tasks.pushing.calibration import Calibration, calibrate
from tasks.pushing.cli import print_conditions
from tasks.pushing.closed_loop import ClosedLoopOptions, PushMPC, run_closed_loop
from tasks.pushing.closed_loop_options import (
    REPLAN_IPOPT_CAP,
    Execution,
    ReplanGrid,
    closed_loop_defaults,
    mpc_solve_options,
)
from tasks.pushing.estimation import Sensing
from tasks.pushing.geometry import FACES, face, footprint_distance, square, squares
from tasks.pushing.model import (
    PUSHER_BODY,
    PUSHER_GEOM,
    PUSHER_PAIR,
    SLIDER_BODY,
    SLIDER_GEOM,
    SLIDER_JOINTS,
    SUPPORT_PREFIX,
    TABLE_GEOM,
    PushingScene,
    SliderParams,
    load_model,
    read_slider_params,
)
from tasks.pushing.problem import build, build_problem, solve_options
from tasks.pushing.progress import ClosedLoopBar
from tasks.pushing.reference import PushReference, pusher_reference
from tasks.pushing.replay import replay, replay_report
from tasks.pushing.request import add_condition_flags, check_conditions, conditions
from tasks.pushing.scenarios import SCENARIOS, Scenario, random_tasks, scenario
from tasks.pushing.sim import Mismatch, SimState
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
    "PUSHER_BODY",
    "PUSHER_GEOM",
    "PUSHER_PAIR",
    "SLIDER_BODY",
    "SLIDER_GEOM",
    "SLIDER_JOINTS",
    "SUPPORT_PREFIX",
    "TABLE_GEOM",
    "Calibration",
    "ClosedLoopBar",
    "ClosedLoopOptions",
    "Execution",
    "Mismatch",
    "REPLAN_IPOPT_CAP",
    "PushMPC",
    "ReplanGrid",
    "Sensing",
    "PushReference",
    "PushingScene",
    "SimState",
    "SliderParams",
    "add_condition_flags",
    "build_problem",
    "calibrate",
    "check_conditions",
    "closed_loop_defaults",
    "clearance",
    "conditions",
    "face",
    "footprint_distance",
    "mpc_solve_options",
    "plan_with",
    "print_conditions",
    "pusher_reference",
    "random_tasks",
    "read_slider_params",
    "replay",
    "replay_report",
    "run_closed_loop",
    "run_validation",
    "scenario",
    "solve_options",
    "square",
    "squares",
]
