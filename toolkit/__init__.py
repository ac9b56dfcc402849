"""Toolkit for planning contact-rich robot manipulation with complementarity constraints."""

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

__all__ = [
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
