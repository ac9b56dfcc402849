"""Feedback around plans: receding-horizon re-planning (MPC), tracking, state estimation."""

from toolkit.control.feedback import LinearFeedback
from toolkit.control.filter import KalmanFilter
from toolkit.control.measurement import Measurement, PoseMeasurement
from toolkit.control.mpc import (
    HorizonRequest,
    RecedingHorizon,
    ReplanRecord,
    SolveTimeClock,
    plan_controls,
)

__all__ = [
    "HorizonRequest",
    "KalmanFilter",
    "LinearFeedback",
    "Measurement",
    "PoseMeasurement",
    "RecedingHorizon",
    "ReplanRecord",
    "SolveTimeClock",
    "plan_controls",
]
