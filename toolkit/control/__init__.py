"""Feedback around plans: receding-horizon re-planning (MPC), tracking, state estimation."""

from toolkit.control.fallback import FallbackSolver
from toolkit.control.feedback import LinearFeedback
from toolkit.control.filter import KalmanFilter
from toolkit.control.interior import Interior, InteriorError, InteriorSolver
from toolkit.control.measurement import Measurement, PoseMeasurement
from toolkit.control.mpc import (
    HorizonRequest,
    RecedingHorizon,
    ReplanRecord,
    SolveTimeClock,
    plan_controls,
)
from toolkit.control.realtime import RealTime, RealTimeSolver
from toolkit.control.replanning import Deadline, Replanning, ReplanReason

__all__ = [
    "Deadline",
    "FallbackSolver",
    "Interior",
    "InteriorError",
    "InteriorSolver",
    "HorizonRequest",
    "KalmanFilter",
    "LinearFeedback",
    "Measurement",
    "PoseMeasurement",
    "RealTime",
    "RealTimeSolver",
    "RecedingHorizon",
    "ReplanReason",
    "ReplanRecord",
    "Replanning",
    "SolveTimeClock",
    "plan_controls",
]
