"""Feedback around plans: receding-horizon re-planning (MPC) and tracking feedback."""

from toolkit.control.feedback import LinearFeedback
from toolkit.control.mpc import HorizonRequest, RecedingHorizon, ReplanRecord, plan_controls

__all__ = ["HorizonRequest", "LinearFeedback", "RecedingHorizon", "ReplanRecord", "plan_controls"]
