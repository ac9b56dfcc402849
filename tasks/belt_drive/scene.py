"""Belt-drive scene: layouts (one source of numbers) and the MJCF generated from them."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from toolkit.errors import ProblemError
from toolkit.fileio import atomic_write_text

#: Table surface height [m] (the table top is the plane z = 0).
TABLE_Z = 0.0

#: Impedance of the edge-length equality: near-hard (the default 0.9-0.95 stretches 10%+).
EDGE_SOLIMP = "0.99 0.999 0.0001"


@dataclass(frozen=True)
class BeltLayout:
    """Geometry and physics of a two-pulley belt drive on a table.

    Pulley 1 stands at the origin on a driven hinge; pulley 2 on a passive hinge carried by a
    tensioner slide along +x whose retracted stop is at ``(x2, y2)``. The belt is a closed 1D
    flexcomp ring of ``n_vertices`` spheres lying on the table around pulley 1.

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
    def belt_length(self) -> float:
        """Rest length of the closed belt centre line (polygon of the vertices) [m]."""
        return self.n_vertices * self.spacing

    @property
    def ring_radius(self) -> float:
        """Radius of the initial belt ring (circumradius of the vertex polygon) [m]."""
        return self.spacing / (2.0 * math.sin(math.pi / self.n_vertices))

    @property
    def ring_center(self) -> np.ndarray:
        """Centre of the initial ring: its +x vertex lies just outside pulley 1's flange [m]."""
        gap = self.flange_extra + 0.004
        return np.array([-(self.ring_radius - self.r1 - self.vertex_radius - gap), 0.0])

    @property
    def pulley1_xy(self) -> np.ndarray:
        """Axis position of pulley 1 [m]."""
        return np.zeros(2)

    @property
    def pulley2_xy(self) -> np.ndarray:
        """Axis position of pulley 2 at the retracted tensioner stop [m]."""
        return np.array([self.x2, self.y2])

    @property
    def expected_ratio(self) -> float:
        """Speed ratio omega2 / omega1 of an ideal belt: r1 / r2 (pitch radius = radius)."""
        return self.r1 / self.r2

    def taut_length(self, distance: float) -> float:
        """Length of an open belt centre line around both pulleys at a centre distance.

        Args:
            distance: Centre distance of the pulleys [m].

        Returns:
            Centre-line length at radius r + vertex_radius on both pulleys [m].
        """
        ra, rb = self.r1 + self.vertex_radius, self.r2 + self.vertex_radius
        if distance <= abs(ra - rb):
            return 2.0 * math.pi * max(ra, rb)
        beta = math.asin((ra - rb) / distance)
        return 2.0 * distance * math.cos(beta) + math.pi * (ra + rb) + 2.0 * beta * (ra - rb)

    def taut_distance(self) -> float:
        """Centre distance at which the belt is just taut around both pulleys [m]."""
        lo, hi = 0.0, self.belt_length
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.taut_length(mid) < self.belt_length else (lo, mid)
        return 0.5 * (lo + hi)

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


NOMINAL = BeltLayout()

#: The built-in layouts: nominal, pulley 2 moved -2 cm / +2 cm, and one out of the belt's reach.
LAYOUTS: dict[str, BeltLayout] = {
    "nominal": NOMINAL,
    "near": replace(NOMINAL, name="near", x2=NOMINAL.x2 - 0.02),
    "far": replace(NOMINAL, name="far", x2=NOMINAL.x2 + 0.02),
    "too_far": replace(NOMINAL, name="too_far", x2=0.40),
}


def get_layout(name: str) -> BeltLayout:
    """Return a built-in layout by name.

    Raises:
        ProblemError: The name is unknown.
    """
    if name not in LAYOUTS:
        raise ProblemError(f"unknown belt layout {name!r}; known: {sorted(LAYOUTS)}")
    return LAYOUTS[name]


def _pulley_body(name: str, radius: float, lay: BeltLayout) -> str:
    h, fe, ft = lay.pulley_height, lay.flange_extra, lay.flange_thickness
    spoke = f'<geom type="box" size="{0.8 * radius:.4f} 0.003 0.001" pos="0 0 {h + ft + 0.001:.4f}"'
    return (
        f'<geom name="{name}_core" class="pulley" type="cylinder" size="{radius:.5f} {h / 2:.5f}" '
        f'pos="0 0 {h / 2:.5f}"/>\n'
        f'<geom name="{name}_flange" class="pulley" type="cylinder" '
        f'size="{radius + fe:.5f} {ft / 2:.5f}" pos="0 0 {h + ft / 2:.5f}"/>\n'
        f'{spoke} class="marker"/>\n'
    )


def scene_xml(lay: BeltLayout, grasp_vertices: tuple[int, ...] = (0,)) -> str:
    """MJCF text of the scene for a layout.

    Args:
        lay: The layout.
        grasp_vertices: Belt vertices that get a (initially inactive) ``connect`` equality
            ``grasp_<i>`` to the mocap body ``hand``.

    Returns:
        The MJCF document.
    """
    lay.validate()
    for i in grasp_vertices:
        if not 0 <= i < lay.n_vertices:
            raise ProblemError(f"grasp vertex {i} outside 0..{lay.n_vertices - 1}")
    cx, cy = lay.ring_center
    rv = lay.vertex_radius
    hand0 = np.array([cx + lay.ring_radius, cy, TABLE_Z + rv])
    eqs = "\n".join(
        f'  <connect name="{h}_{i}" body1="belt_{i}" body2="{h}" anchor="0 0 0" '
        f'active="false" solref="0.004 1"/>'
        for i in grasp_vertices
        for h in ("hand", "hand2")
    )
    x2, y2 = lay.x2, lay.y2
    return f"""<mujoco model="belt_drive_{lay.name}">
<!-- Generated by tasks.belt_drive.scene.scene_xml from layout {lay.name!r}: edit the layout. -->
<compiler angle="radian" autolimits="true"/>
<option timestep="{lay.timestep}" integrator="implicitfast" cone="elliptic" impratio="10"
        gravity="0 0 -9.81"/>
<size memory="64M"/>
<visual><global offwidth="800" offheight="600"/></visual>
<default>
  <default class="pulley">
    <geom contype="1" conaffinity="1" friction="{lay.belt_friction} 0.005 0.0001"
          rgba="0.6 0.6 0.65 1" density="2700"/>
  </default>
  <default class="marker">
    <geom contype="0" conaffinity="0" rgba="0.9 0.2 0.1 1" mass="0"/>
  </default>
</default>
<worldbody>
  <light pos="0 0 1" dir="0 0 -1"/>
  <geom name="table" type="box" size="0.5 0.4 0.01" pos="0.1 0 {TABLE_Z - 0.01}"
        contype="2" conaffinity="2" priority="1" friction="{lay.table_friction} 0.005 0.0001"
        rgba="0.85 0.8 0.7 1"/>
  <body name="pulley1" pos="0 0 {TABLE_Z}">
    <joint name="pulley1_hinge" type="hinge" axis="0 0 1" damping="0.001"/>
{_pulley_body("pulley1", lay.r1, lay)}  </body>
  <body name="tensioner" pos="{x2} {y2} {TABLE_Z}">
    <joint name="tensioner_slide" type="slide" axis="1 0 0" range="0 {lay.tensioner_travel}"
           damping="2"/>
    <geom name="carriage" type="box" size="0.01 0.01 0.002" pos="0 0 -0.003" mass="0.2"
          contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
    <body name="pulley2">
      <joint name="pulley2_hinge" type="hinge" axis="0 0 1" damping="0.0001"/>
{_pulley_body("pulley2", lay.r2, lay)}    </body>
  </body>
  <body name="hand" mocap="true" pos="{hand0[0]:.6f} {hand0[1]:.6f} {hand0[2]:.6f}">
    <geom name="hand" type="sphere" size="0.008" contype="0" conaffinity="0"
          rgba="0.1 0.4 0.9 0.6"/>
  </body>
  <body name="hand2" mocap="true" pos="{hand0[0]:.6f} {hand0[1]:.6f} {hand0[2] + 0.2:.6f}">
    <geom name="hand2" type="sphere" size="0.008" contype="0" conaffinity="0"
          rgba="0.1 0.8 0.3 0.6"/>
  </body>
  <flexcomp name="belt" type="circle" count="{lay.n_vertices + 1} 1 1"
            spacing="{lay.spacing} {lay.spacing} {lay.spacing}" radius="{rv}" dim="1" dof="full"
            mass="{lay.belt_mass}" pos="{cx:.6f} {cy:.6f} {TABLE_Z + rv:.6f}" rgba="0.1 0.1 0.1 1">
    <edge equality="true" solref="{lay.edge_solref} 1" solimp="{EDGE_SOLIMP}"/>
    <contact condim="3" friction="{lay.belt_friction} 0.005 0.0001" contype="3"
             conaffinity="3" selfcollide="none" solref="0.004 1"/>
  </flexcomp>
</worldbody>
<equality>
{eqs}
</equality>
<actuator>
  <velocity name="drive" joint="pulley1_hinge" kv="5" ctrlrange="-10 10"/>
  <motor name="tensioner" joint="tensioner_slide" gear="1" ctrlrange="-10 10"/>
</actuator>
</mujoco>
"""


def write_scene(lay: BeltLayout, path: str | Path, grasp_vertices: tuple[int, ...] = (0,)) -> Path:
    """Write the scene MJCF of a layout atomically and return its path."""
    return atomic_write_text(path, scene_xml(lay, grasp_vertices))
