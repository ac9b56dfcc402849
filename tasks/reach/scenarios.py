"""Reach scenarios: start configuration, end-effector goal, box obstacles, timing, formulation."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from toolkit.errors import ProblemError
from toolkit.geometry.shapes import Obstacle

#: The two ways of writing the obstacle constraints (see :func:`tasks.reach.problem.build`).
FORMULATIONS = ("signed_distance", "polytope")
OBSTACLE_HEIGHT = 0.2
"""Full height [m] of the scenario boxes (standing on the floor, z from 0 to 0.2; the arm
moves at z = 0.1 m)."""


def standing_box(
    name: str, center_xy, half_xy, yaw: float = 0.0, height: float = OBSTACLE_HEIGHT
) -> Obstacle:
    """A box standing on the floor (z = 0) as a Coal obstacle.

    Args:
        name: geom name in the MJCF.
        center_xy: (x, y) of its centre [m].
        half_xy: half side lengths (hx, hy) [m].
        yaw: rotation about z [rad].
        height: full height [m].

    Returns:
        The obstacle: Coal box (``halfSide`` = (hx, hy, height / 2)) centred at height / 2.
    """
    size = 2.0 * np.asarray(half_xy, dtype=float)
    ob = Obstacle.planar_box(name, center_xy, size, yaw, height)
    return dataclasses.replace(ob, position=np.r_[ob.position[:2], height / 2])


@dataclass(frozen=True)
class Scenario:
    """A reach: start configuration, end-effector goal, obstacles and timing.

    Attributes:
        name: scenario name.
        q_start: start joint angles (3,) [rad] (the end effector starts at A = ee(q_start)).
        goal: end-effector goal B (x, y) [m], reached at rest.
        obstacles: the boxes (Coal boxes, see :func:`standing_box`), written into the MJCF.
        duration: motion time [s].
        N: grid intervals.
        margin: planned clearance between links and obstacles [m] (> 0).
        via: joint configurations [rad] the initial guess passes through, evenly spaced in
            time (a collision-free guess helps the polytope formulation most).
        formulation: obstacle constraints, "signed_distance" or "polytope".
        v_max: joint speed bound of the planner [rad/s] (a planning choice, not in the MJCF).
    """

    name: str
    q_start: tuple[float, float, float]
    goal: tuple[float, float]
    obstacles: tuple[Obstacle, ...]
    duration: float = 2.0
    N: int = 40
    margin: float = 0.01
    via: tuple[tuple[float, float, float], ...] = ()
    formulation: str = "signed_distance"
    v_max: float = 20.0

    def __post_init__(self) -> None:
        if self.formulation not in FORMULATIONS:
            raise ProblemError(
                f"unknown formulation {self.formulation!r}; choose from {FORMULATIONS}"
            )
        if not self.margin > 0:
            raise ProblemError(f"reach: margin must be > 0 [m], got {self.margin}")
        if not (self.duration > 0 and self.N >= 1 and self.v_max > 0):
            raise ProblemError(
                f"reach: need duration > 0, N >= 1, v_max > 0 (got {self.duration}, {self.N}, "
                f"{self.v_max})"
            )
        bad = [ob for ob in self.obstacles if not isinstance(ob, Obstacle)]
        if bad:
            raise ProblemError(f"reach: obstacles must be toolkit Obstacles, got {bad}")


SCENARIOS = {
    "two_boxes": Scenario(
        name="two_boxes",
        q_start=(-0.9, 0.9, 0.6),
        goal=(0.35, 0.65),
        obstacles=(
            standing_box("obstacle_1", (0.62, 0.05), (0.07, 0.07)),
            standing_box("obstacle_2", (0.15, 0.42), (0.06, 0.06)),
        ),
        via=((-0.9, 0.55, 1.9), (-1.15, 2.2, 1.6)),
    ),
}
