"""Belt-drive scenarios: the layouts from which the scene's MJCF is generated."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from toolkit.errors import ProblemError


@dataclass(frozen=True)
class Scenario:
    """Geometry and physics of a two-pulley belt drive on a table (the scene generator's input).

    Pulley 1 stands at the origin on a driven hinge; pulley 2 on a passive hinge carried by a
    tensioner slide along +x whose retracted stop is at ``(x2, y2)``. The belt is a closed 1D
    flexcomp ring of ``n_vertices`` spheres lying on the table around pulley 1. The scene
    (:func:`tasks.belt_drive.scene.scene_xml`) is generated from these numbers; the planner and
    the checks read them back from the compiled MuJoCo model (:func:`tasks.belt_drive.load_model`).
    ``tensioner_force`` and ``drive_speed`` are the controls of the transmission test.

    Attributes:
        name: Layout name.
        x2: Retracted position of pulley 2 along x [m].
        y2: Position of pulley 2 along y [m].
        r1: Radius of pulley 1 (pitch radius) [m].
        r2: Radius of pulley 2 [m].
        pulley_height: Height of the pulley cores above the table [m].
        flange_extra: Flange radius minus pulley radius [m].
        flange_thickness: Flange thickness [m].
        n_vertices: Number of belt vertices.
        spacing: Rest distance between neighbouring belt vertices [m].
        vertex_radius: Belt vertex (sphere) radius [m].
        belt_mass: Total belt mass [kg].
        belt_friction: Belt-pulley friction coefficient.
        table_friction: Belt-table friction coefficient.
        edge_solref: Time constant of the belt's edge-length equality [s].
        tensioner_travel: Travel of the tensioner slide from its retracted stop [m].
        tensioner_force: Constant tensioner force after release [N].
        drive_speed: Speed of pulley 1 in the transmission test [rad/s].
        timestep: Simulation step [s].
    """

    name: str = "nominal"
    x2: float = 0.18
    y2: float = 0.0
    r1: float = 0.05
    r2: float = 0.025
    pulley_height: float = 0.03
    flange_extra: float = 0.006
    flange_thickness: float = 0.004
    n_vertices: int = 80
    spacing: float = 0.011
    vertex_radius: float = 0.005
    belt_mass: float = 0.1
    belt_friction: float = 1.0
    table_friction: float = 0.1
    edge_solref: float = 0.008
    tensioner_travel: float = 0.16
    tensioner_force: float = 3.0
    drive_speed: float = 2.0
    timestep: float = 0.002

    @property
    def ring_radius(self) -> float:
        """Radius of the initial belt ring (circumradius of the vertex polygon) [m]."""
        return self.spacing / (2.0 * math.sin(math.pi / self.n_vertices))

    @property
    def ring_center(self) -> np.ndarray:
        """Centre of the initial ring: its +x vertex lies just outside pulley 1's flange [m]."""
        gap = self.flange_extra + 0.004
        return np.array([-(self.ring_radius - self.r1 - self.vertex_radius - gap), 0.0])

    def validate(self) -> None:
        """Raise ProblemError if the numbers cannot make a scene."""
        positive = ("r1", "r2", "pulley_height", "spacing", "vertex_radius", "belt_mass")
        for key in positive:
            if not getattr(self, key) > 0:
                raise ProblemError(f"belt layout {self.name!r}: {key} must be > 0")
        if self.n_vertices < 12:
            raise ProblemError(f"belt layout {self.name!r}: n_vertices must be >= 12")
        if self.spacing <= 2.0 * self.vertex_radius:
            raise ProblemError(
                f"belt layout {self.name!r}: spacing {self.spacing} must exceed the vertex "
                f"diameter {2 * self.vertex_radius}"
            )
        clearance = math.hypot(self.x2, self.y2) - (self.r1 + self.r2 + 2 * self.flange_extra)
        if clearance <= 0:
            raise ProblemError(f"belt layout {self.name!r}: pulleys overlap")

    def to_dict(self) -> dict:
        """All fields as a JSON-friendly dict."""
        return asdict(self)


NOMINAL = Scenario()

#: The built-in layouts: nominal, pulley 2 moved -2 cm / +2 cm, and one out of the belt's reach.
SCENARIOS: dict[str, Scenario] = {
    "nominal": NOMINAL,
    "near": replace(NOMINAL, name="near", x2=NOMINAL.x2 - 0.02),
    "far": replace(NOMINAL, name="far", x2=NOMINAL.x2 + 0.02),
    "too_far": replace(NOMINAL, name="too_far", x2=0.40),
}
