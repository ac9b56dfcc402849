"""Pendulum scenarios: the benchmark settings of docs/model_and_physics.md#benchmark-systems."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Scenario:
    """One pendulum problem: from rest at ``theta0`` to upright (θ = π) at rest.

    Attributes:
        name: problem name.
        model: MJCF file under ``models/pendulum/`` (its masses, walls, limits).
        N: number of intervals.
        dt: step of a fixed-duration problem [s] (duration N·dt).
        theta0: initial angle [rad] (0 hangs down), at rest.
        min_time: free duration within ``t_bounds``, objective T + effort_weight ∫u² dt.
        t_bounds: duration bounds [s] (min_time only).
        t_guess: duration guess [s] (min_time only).
        effort_weight: weight of the effort ∫u² dt [1/(N·m)²·s⁻¹].
        walls: the tip meets the model's soft walls (complementarity pairs).
    """

    name: str
    model: str = "scene.xml"
    N: int = 150
    dt: float = 0.05
    theta0: float = 0.0
    min_time: bool = False
    t_bounds: tuple[float, float] = (0.2, 20.0)
    t_guess: float = 5.0
    effort_weight: float = 1.0
    walls: bool = False


#: The built-in scenarios (benchmark names ``pendulum_<key>``).
SCENARIOS = {
    "swing_up": Scenario("pendulum_swing_up"),
    "min_time": Scenario("pendulum_min_time", N=100, min_time=True, effort_weight=1e-3),
    "soft_walls": Scenario(
        "pendulum_soft_walls", model="walls.xml", theta0=np.pi - 0.2, walls=True
    ),
}
