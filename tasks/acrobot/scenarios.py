"""Acrobot scenarios: the benchmark setting of docs/model_and_physics.md#benchmark-systems."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Scenario:
    """Swing up from rest at ``q0`` to ``q_goal`` at rest in N·dt seconds, minimising ∫u² dt.

    Attributes:
        name: problem name.
        model: MJCF file under ``models/acrobot/``.
        N: number of intervals.
        dt: step [s].
        q0: initial angles (shoulder, elbow) [rad]; (0, 0) hangs down.
        q_goal: final angles [rad]; (π, 0) is upright.
    """

    name: str
    model: str = "scene.xml"
    N: int = 100
    dt: float = 0.05
    q0: tuple[float, float] = (0.0, 0.0)
    q_goal: tuple[float, float] = (3.141592653589793, 0.0)


#: The built-in scenarios (benchmark names ``acrobot_<key>``).
SCENARIOS = {"swing_up": Scenario("acrobot_swing_up")}
