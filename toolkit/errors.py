"""Exception hierarchy: every error the toolkit raises on bad input is a ToolkitError."""

from __future__ import annotations


class ToolkitError(Exception):
    """Base class of all errors raised by the toolkit on bad input or failed requests."""


class ModelError(ToolkitError):
    """An MJCF/URDF model is malformed, truncated by a parser, or inconsistent with MuJoCo."""


class FrameError(ModelError):
    """A frame, body, joint or geometry name is unknown."""


class ProblemError(ToolkitError):
    """An optimal-control problem statement is inconsistent (sizes, bounds, names, values)."""


class ShapeError(ProblemError):
    """An array or expression has the wrong shape."""


class SolverOptionError(ToolkitError):
    """A solver option is unknown, unusable on this machine or inconsistent."""


class SolverError(ToolkitError):
    """The solver could not be run (not raised for a solve that merely fails to converge)."""


class InfeasibleError(ToolkitError):
    """A request is infeasible before or after solving (e.g. goal inside an obstacle)."""


class GeometryError(ToolkitError):
    """A collision shape or obstacle is malformed or unsupported."""


class DataError(ToolkitError):
    """Measured data has the wrong shape, non-finite values or inconsistent time stamps."""


class SimulationError(ToolkitError):
    """A MuJoCo rollout could not be set up or diverged."""


class PlanFileError(ToolkitError):
    """A saved plan file is missing, corrupt or of an unknown version."""
