"""Arm-belt scenarios: a belt-drive layout and the dual-arm cell that routes its belt."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from tasks.belt_drive import SCENARIOS as BELT_SCENARIOS
from tasks.belt_drive import Scenario as BeltScenario
from tasks.belt_drive import layout, random_layouts
from toolkit.errors import ProblemError


@dataclass(frozen=True)
class Scenario:
    """One layout of the belt drive and the two Pandas that carry its belt.

    The left arm stands at ``(base_x, +base_y)`` facing -y (yaw -90 deg) and holds the belt's
    hand a (the strand on the +w side of the line of centres); the right arm at
    ``(base_x, -base_y)`` facing +y holds hand b. Both bases stand on the table top.

    Attributes:
        name: Scenario name.
        belt: The belt-drive layout (:class:`tasks.BeltScenario`).
        base_x: x of both arm bases [m].
        base_y: |y| of the arm bases [m].
        dt: Grid step of the joint-space tracking problem [s].
        arm_margin: Smallest clearance between the two arms' collision geometry [m].
        obstacle_margin: Smallest clearance of an arm to a pulley, the tensioner or the table [m].
        settle_time: Time with the tensioner pushing before the drive test [s].
        revolutions: Turns of pulley 1 in the drive test.
    """

    name: str = "nominal"
    belt: BeltScenario = field(default_factory=lambda: BELT_SCENARIOS["nominal"])
    base_x: float = 0.12
    base_y: float = 0.55
    dt: float = 0.1
    arm_margin: float = 0.01
    obstacle_margin: float = 0.002
    settle_time: float = 1.0
    revolutions: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.belt, BeltScenario):
            raise ProblemError(f"arm_belt: belt must be a belt_drive Scenario, got {self.belt!r}")
        for key in ("base_y", "dt", "arm_margin", "obstacle_margin", "settle_time", "revolutions"):
            val = getattr(self, key)
            if not (isinstance(val, int | float) and math.isfinite(val) and val > 0):
                raise ProblemError(f"arm_belt: {key} must be a number > 0, got {val!r}")
        if not math.isfinite(self.base_x):
            raise ProblemError(f"arm_belt: base_x must be finite, got {self.base_x!r}")

    def bases(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions (3,) [m] of the left and right arm bases (on the table top)."""
        return (np.array([self.base_x, self.base_y, 0.0]),
                np.array([self.base_x, -self.base_y, 0.0]))  # fmt: skip

    def to_dict(self) -> dict:
        """JSON-friendly dict (the belt layout nested)."""
        return asdict(self) | {"belt": self.belt.to_dict()}


def scenario(
    x2: float, y2: float, r1: float, r2: float, belt_length: float | None = None, **cell
) -> Scenario:
    """A scenario for a layout from its numbers (the belt of :func:`tasks.layout`).

    Args:
        x2: Retracted x of pulley 2 [m].
        y2: y of pulley 2 [m].
        r1: Radius of pulley 1 [m].
        r2: Radius of pulley 2 [m].
        belt_length: Belt rest length [m] (None: the layout's default belt).
        **cell: Further :class:`Scenario` fields (bases, margins, ...).

    Raises:
        ProblemError: Numbers the belt cannot span, or bad cell settings.
    """
    lay = layout(x2, y2, r1, r2, belt_length=belt_length)
    return Scenario(name=lay.name, belt=lay, **cell)


def random_scenarios(n: int, seed: int = 0) -> list[Scenario]:
    """``n`` seeded layouts in the belt benchmark's range (its draws, ``random_layouts``)."""
    return [Scenario(name=lay.name, belt=lay) for lay in random_layouts(n, seed)]


#: The built-in scenarios: the belt's nominal layout and the README's two others.
SCENARIOS: dict[str, Scenario] = {
    "nominal": Scenario(),
    "spread": Scenario(name="spread", belt=layout(0.2, 0.0, 0.04, 0.03)),
    "off_axis": Scenario(name="off_axis", belt=layout(0.17, 0.06, 0.05, 0.025)),
}
