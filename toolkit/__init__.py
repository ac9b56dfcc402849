"""Toolkit for planning contact-rich robot manipulation with complementarity constraints."""

from toolkit import geometry, sim, viz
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
from toolkit.estimation import EstimationResult, Estimator, Experiment, estimate, nrmse
from toolkit.feedback import LinearFeedback
from toolkit.geometry import CollisionBody, audit_plan, audit_trajectory, distance_function
from toolkit.mjcf_check import compare_with_mujoco
from toolkit.mpc import HorizonRequest, RecedingHorizon, ReplanRecord, plan_controls
from toolkit.plan import Plan
from toolkit.problem import Phase, Problem
from toolkit.robot import Robot
from toolkit.solve import SolveOptions, Solver, solve
from toolkit.transcription import Transcription

__all__ = [
    "CollisionBody",
    "EstimationResult",
    "Estimator",
    "Experiment",
    "audit_plan",
    "audit_trajectory",
    "distance_function",
    "estimate",
    "geometry",
    "nrmse",
    "sim",
    "viz",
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
