"""Belt-drive scenarios: the layouts the scene's MJCF is generated from, and their default belt."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from tasks.belt_drive.grasp import GRASP_OFFSETS, HAND_RADIUS, pick_offset, strand_need
from tasks.belt_drive.tuning import CARRY_MIN, CARRY_ROOM, STRAND_MARGIN
from toolkit.errors import ProblemError, ToolkitError


@dataclass(frozen=True)
class Scenario:
    """Geometry and physics of a two-pulley belt drive on a table (the scene generator's input).

    Pulley 1 stands at the origin on a driven hinge; pulley 2 on a passive hinge carried by a
    tensioner slide along the line of centres (away from pulley 1) whose retracted stop is at
    ``(x2, y2)``. The belt is a closed 1D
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
        """Centre of the initial ring [m]: behind pulley 1 on the line of centres.

        Vertex 0 (the ring's first vertex, along :attr:`slide_axis`) lies just outside pulley
        1's flange, towards pulley 2: the belt is laid round pulley 1 the way the drive runs.
        """
        gap = self.flange_extra + 0.004
        return 0.0 - (self.ring_radius - self.r1 - self.vertex_radius - gap) * self.slide_axis

    @property
    def belt_length(self) -> float:
        """Rest length of the belt: perimeter of the initial vertex polygon [m]."""
        return self.n_vertices * self.spacing

    @property
    def slide_axis(self) -> np.ndarray:
        """Unit direction of the tensioner slide in the table plane (pulley 1 to pulley 2)."""
        d = np.array([self.x2, self.y2], dtype=float)
        return d / np.linalg.norm(d)

    @property
    def center_distance(self) -> float:
        """Distance of the pulley axes with the tensioner retracted [m]."""
        return math.hypot(self.x2, self.y2)

    def open_length(self, extension: float = 0.0) -> float:
        """Length of the taut belt centre line round both pulleys, the slide extended [m].

        The centre line runs at r + vertex_radius on each pulley (tangent lines and arcs).

        Args:
            extension: Tensioner extension beyond the retracted stop [m].
        """
        rv = self.vertex_radius
        return open_belt_length(self.center_distance + extension, self.r1 + rv, self.r2 + rv)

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
        ring = np.hypot(*(np.array([self.x2, self.y2]) - self.ring_center)) - self.ring_radius
        if ring < self.r2 + self.flange_extra + 2 * self.vertex_radius:
            raise ProblemError(
                f"belt layout {self.name!r}: the belt's initial ring around pulley 1 "
                f"(radius {self.ring_radius:.3f} m) reaches pulley 2"
            )

    def to_dict(self) -> dict:
        """All fields as a JSON-friendly dict."""
        return asdict(self)


def open_belt_length(distance: float, ra: float, rb: float) -> float:
    """Length of an open belt (tangent lines and arcs) round two circles [m].

    Args:
        distance: Centre distance [m].
        ra: Radius of the first circle [m].
        rb: Radius of the second circle [m].
    """
    if distance <= abs(ra - rb):
        return 2.0 * math.pi * max(ra, rb)
    beta = math.asin((ra - rb) / distance)
    return 2.0 * distance * math.cos(beta) + math.pi * (ra + rb) + 2.0 * beta * (ra - rb)


NOMINAL = Scenario()

#: Target rest distance of neighbouring vertices of a generated belt [m] (the nominal's).
TARGET_SPACING = NOMINAL.spacing
#: Belt mass per length [kg/m] (the nominal's).
MASS_PER_LENGTH = NOMINAL.belt_mass / NOMINAL.belt_length
#: The vertex count of a generated belt is a multiple of this (the keypoint grid needs it).
VERTEX_MULTIPLE = 10


def mid_travel_belt_length(x2: float, y2: float, r1: float, r2: float) -> float:
    """The belt that is taut round both pulleys with the tensioner at mid-travel [m]."""
    base = replace(NOMINAL, x2=x2, y2=y2, r1=r1, r2=r2)
    return base.open_length(0.5 * base.tensioner_travel)


#: The identified keypoint belt is this much longer than the generated belt's rest length
#: (the stretch test's settled length: 1.0041-1.0044 on the benchmark's 10 layouts, seed 0).
IDENTIFIED_STRETCH = 1.0042


def carry_margin_m(distance: float, r1: float, r2: float, long_side: float, strand: float) -> float:
    """Belt [m] the long side has to spare while the grasped strand is carried over pulley 2.

    The routing's tightest moment (:func:`tasks.belt_drive.checks.carry_margin`): the hands
    hold the grasped strand taut across the line of centres, its middle STRAND_MARGIN beyond
    pulley 2's flange, and the long side runs from both hands round pulley 1's back:
    ``L_long - (2 hypot(u, L_strand / 2) + pi (r1 + r_v))``, u the middle's distance from
    pulley 1.

    Args:
        distance: Centre distance with the tensioner retracted [m].
        r1: Radius of pulley 1 [m].
        r2: Radius of pulley 2 [m].
        long_side: Rest length of the long side (hand a round pulley 1 to hand b) [m].
        strand: Rest length of the grasped strand (hand a round pulley 2 to hand b) [m].
    """
    rv, fe = NOMINAL.vertex_radius, NOMINAL.flange_extra
    u = distance + r2 + fe + rv + STRAND_MARGIN
    return long_side - (2.0 * math.hypot(u, 0.5 * strand) + math.pi * (r1 + rv))


def _strand_edges(n: int, spacing: float, r2: float) -> int:
    """Edges 2k of the grasped strand (:func:`tasks.belt_drive.keypoints.grasp_offset`)."""
    rv, fe = NOMINAL.vertex_radius, NOMINAL.flange_extra
    k = pick_offset(n, spacing, strand_need(r2, r2 + fe, HAND_RADIUS, rv))
    return 2 * (GRASP_OFFSETS[0] if k is None else k)


def belt_carry_margin(x2: float, y2: float, r1: float, r2: float, length: float) -> float:
    """:func:`carry_margin_m` of a generated belt of ``length`` [m] on a layout [m].

    The belt's vertex count and grasp offset as :func:`tasks.belt_drive.scenarios.layout` and
    :func:`tasks.belt_drive.keypoints.grasp_offset` choose them (the grasp from the rest
    spacing), the lengths on the identified belt's (IDENTIFIED_STRETCH: the planner's check
    agrees within ~0.5 mm).
    """
    n = VERTEX_MULTIPLE * max(2, int(length / TARGET_SPACING / VERTEX_MULTIPLE))
    ident = IDENTIFIED_STRETCH * length
    strand = ident * _strand_edges(n, length / n, r2) / n  # the grasp from the rest spacing
    return carry_margin_m(math.hypot(x2, y2), r1, r2, ident - strand, strand)


def default_belt_length(x2: float, y2: float, r1: float, r2: float) -> float:
    """The belt a user would buy for a drive [m]: the mid-travel belt, or longer for the carry.

    Taut round both pulleys with the tensioner at mid-travel, unless that belt can hardly be
    carried over pulley 2 (:func:`belt_carry_margin` < CARRY_MIN: a large pulley 2, whose
    two-hand carry needs more belt): then the belt that leaves CARRY_ROOM to spare, at most
    the longest the tensioner can take up (the tensioner seats it farther out than mid-travel).
    """
    base = replace(NOMINAL, x2=x2, y2=y2, r1=r1, r2=r2)
    rv, dist = base.vertex_radius, base.center_distance
    mid = length = open_belt_length(dist + 0.5 * base.tensioner_travel, r1 + rv, r2 + rv)
    longest = open_belt_length(dist + base.tensioner_travel, r1 + rv, r2 + rv)
    if belt_carry_margin(x2, y2, r1, r2, length) >= CARRY_MIN:
        return length
    for _ in range(20):  # the strand's edges change in steps: a few rounds
        short = CARRY_ROOM - belt_carry_margin(x2, y2, r1, r2, length)
        if short <= 0 or length >= longest:
            break
        length = min(longest, length + short + 1e-4)
    # a step can overshoot where the vertex count jumps: back off by 1 mm while the room lasts
    while length - 1e-3 > mid and belt_carry_margin(x2, y2, r1, r2, length - 1e-3) >= CARRY_ROOM:
        length -= 1e-3
    return length


def belt_span(scenario: Scenario) -> tuple[float, float]:
    """Shortest and longest belt [m] the drive can tension (slide retracted / fully out)."""
    return scenario.open_length(0.0), scenario.open_length(scenario.tensioner_travel)


def layout(
    x2: float,
    y2: float,
    r1: float,
    r2: float,
    belt_length: float | None = None,
    name: str | None = None,
) -> Scenario:
    """A layout from its numbers: pulley 2's retracted position, both radii, the belt length.

    The belt gets a multiple of VERTEX_MULTIPLE vertices at (about) TARGET_SPACING apart, never
    closer, and the nominal belt's mass per length.

    Args:
        x2: Retracted position of pulley 2 along x [m].
        y2: Position of pulley 2 along y [m].
        r1: Radius of pulley 1 [m].
        r2: Radius of pulley 2 [m].
        belt_length: Belt rest length [m] (default :func:`default_belt_length`).
        name: Layout name (default from the numbers in mm, e.g. ``x200_y0_r40_35_L826mm``).

    Raises:
        ProblemError: The pulleys overlap, or the belt is too long or too short for the drive
            (the message names the lengths it could be).
    """
    vals = {"x2": x2, "y2": y2, "r1": r1, "r2": r2}
    if not all(math.isfinite(v) for v in vals.values()):
        raise ProblemError(f"belt layout: non-finite numbers {vals}")
    if belt_length is None:
        belt_length = default_belt_length(x2, y2, r1, r2)
    if not (math.isfinite(belt_length) and belt_length > 0):
        raise ProblemError(f"belt layout: belt length must be > 0 [m], got {belt_length}")
    if name is None:
        mm = [round(1000 * v) for v in (x2, y2, r1, r2, belt_length)]
        name = "x{}_y{}_r{}_{}_L{}mm".format(*mm).replace("-", "m")
    n = VERTEX_MULTIPLE * max(2, int(belt_length / TARGET_SPACING / VERTEX_MULTIPLE))
    scen = replace(NOMINAL, name=name, x2=float(x2), y2=float(y2), r1=float(r1), r2=float(r2),
                   n_vertices=n, spacing=belt_length / n,
                   belt_mass=MASS_PER_LENGTH * belt_length)  # fmt: skip
    check_span(scen)
    scen.validate()
    return scen


def check_span(scenario: Scenario) -> None:
    """Raise ProblemError unless the tensioner can take up the belt's slack.

    Raises:
        ProblemError: The pulleys overlap, or the belt is shorter than the open belt round the
            retracted pulleys or longer than round the fully extended ones; the message names
            the length the drive needs.
    """
    s = scenario
    if s.center_distance <= s.r1 + s.r2 + 2 * s.flange_extra:
        raise ProblemError(f"belt layout {s.name!r}: pulleys overlap")
    lo, hi = belt_span(s)
    mid = s.open_length(0.5 * s.tensioner_travel)
    have = s.belt_length
    if not lo <= have <= hi:
        what = "too long" if have > hi else "too short"
        raise ProblemError(
            f"belt layout {s.name!r}: a {have:.3f} m belt is {what} for this drive: it needs "
            f"{lo:.3f}-{hi:.3f} m (tensioner travel {s.tensioner_travel} m), "
            f"{mid:.3f} m with the tensioner at mid-travel"
        )


#: The built-in layouts: nominal, pulley 2 moved -2 cm / +2 cm, and one out of the belt's reach.
SCENARIOS: dict[str, Scenario] = {
    "nominal": NOMINAL,
    "near": replace(NOMINAL, name="near", x2=NOMINAL.x2 - 0.02),
    "far": replace(NOMINAL, name="far", x2=NOMINAL.x2 + 0.02),
    "too_far": replace(NOMINAL, name="too_far", x2=0.40),
}

#: The range of the random layouts: centre distance [m], direction of pulley 2 [deg], radii [m].
DISTANCE, ANGLE, RADIUS = (0.15, 0.30), (-30.0, 30.0), (0.02, 0.05)


def random_layouts(n: int, seed: int = 0) -> list[Scenario]:
    """``n`` seeded layouts in the range above, each with its default belt.

    Draws whose pulleys overlap (the short end of the range) are skipped.
    """
    rng = np.random.default_rng(seed)
    out: list[Scenario] = []
    while len(out) < n:
        d, a = rng.uniform(*DISTANCE), math.radians(rng.uniform(*ANGLE))
        r1, r2 = rng.uniform(*RADIUS, size=2)
        try:
            out.append(layout(d * math.cos(a), d * math.sin(a), r1, r2))
        except ToolkitError:
            continue
    return out
