"""Toolkit for planning contact-rich robot manipulation with complementarity constraints."""

from toolkit.complementarity import Homotopy, Pair, Side
from toolkit.errors import (
    DataError,
    FrameError,
    GeometryError,
    InfeasibleError,
    ModelError,
    PlanFileError,
    ProblemError,
    ShapeError,
    SimulationError,
    SolverError,
    SolverOptionError,
    ToolkitError,
)
from toolkit.feedback import LinearFeedback
from toolkit.mjcf_check import compare_with_mujoco
from toolkit.mpc import HorizonRequest, RecedingHorizon, ReplanRecord, plan_controls
from toolkit.plan import Plan
from toolkit.problem import Phase, Problem
from toolkit.robot import Robot
from toolkit.solve import SolveOptions, Solver, solve
from toolkit.transcription import Transcription

__all__ = [
    "Homotopy",
    "HorizonRequest",
    "LinearFeedback",
    "RecedingHorizon",
    "ReplanRecord",
    "plan_controls",
    "Pair",
    "Phase",
    "Plan",
    "Problem",
    "Robot",
    "Side",
    "SolveOptions",
    "Solver",
    "Transcription",
    "compare_with_mujoco",
    "solve",
    "DataError",
    "FrameError",
    "GeometryError",
    "InfeasibleError",
    "ModelError",
    "PlanFileError",
    "ProblemError",
    "ShapeError",
    "SimulationError",
    "SolverError",
    "SolverOptionError",
    "ToolkitError",
]
