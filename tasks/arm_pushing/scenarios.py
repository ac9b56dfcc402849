"""Arm-pushing scenarios: the placement, the reachable goal region, built-in and random pushes."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from toolkit.errors import InfeasibleError, ProblemError

START = (0.05, -0.55, 0.0)
"""The slider's start in the base frame [m, m, rad] (docs/model_and_physics.md#arm-in-mujoco)."""
REACH = (0.45, 0.65)
"""Accepted goal distances from the base axis [m]: joint-limit margin >= 0.5 rad there."""
BEARING = (-np.pi / 2, np.pi / 6)
"""Accepted goal bearings about the base axis [rad] (-90 to +30 degrees)."""


@dataclass(frozen=True)
class Scenario:
    """A push by the arm: goal and obstacles relative to the slider's start, as plan_pushing.

    Attributes:
        name: scenario name.
        goal: goal slider pose relative to the start (dx, dy, theta) [m, m, rad].
        obstacles: standing boxes (x, y, half side, height) [m], x, y relative to the start.
        start: the slider's start pose in the base frame [m, m, rad].
        faces: pushed face per phase (one phase per face).
        N: grid intervals per phase.
        duration: push duration [s] (one face).
        margin: smallest planned distance of every arm and tool geom to obstacles, table and
            slider (the tool tip on the pushed face excepted) [m].
        slider_margin: smallest planned slider-obstacle distance [m].
        link_clearance: plan the arm's clearances (False: only the slider avoids obstacles).
        v_max: tool tip speed bound [m/s].
        screen_distance: arm-object pairs that come within this distance [m] of each other
            on the guess (or on a plan found without them) get clearance rows.
        sequence: a mode sequence: the point pusher's scenario whose faces, free durations
            and turn bounds it takes (planned at the slider level, the arm through IK).
        meta: notes carried along (not used by the planner).
    """

    name: str
    goal: tuple[float, float, float]
    obstacles: tuple[tuple[float, float, float, float], ...] = ()
    start: tuple[float, float, float] = START
    faces: tuple[str, ...] = ("left",)
    N: int = 50
    duration: float = 10.0
    margin: float = 0.01
    slider_margin: float = 0.005
    link_clearance: bool = True
    v_max: float = 0.08
    screen_distance: float = 0.08
    sequence: str | None = None
    meta: dict = field(default_factory=dict, compare=False)

    def absolute_goal(self) -> tuple[float, float, float]:
        """The goal pose in the base frame [m, m, rad]."""
        s, g = self.start, self.goal
        return (s[0] + g[0], s[1] + g[1], s[2] + g[2])

    def absolute_obstacles(self) -> list[tuple[float, float, float, float]]:
        """Obstacle rows (x, y, half, height) in the base frame [m]."""
        return [(self.start[0] + x, self.start[1] + y, h, z) for x, y, h, z in self.obstacles]


SCENARIOS = {
    "free": Scenario("free", goal=(0.35, 0.15, 0.0), duration=8.0, N=40),
    "corridor": Scenario(
        "corridor",
        goal=(0.5, 0.5, 0.0),
        obstacles=((0.5, 0.62, 0.05, 0.1), (0.5, 0.38, 0.05, 0.1)),
    ),
    "mode_sequence": Scenario(
        "mode_sequence", goal=(0.0, 0.0, -np.pi), faces=("left", "top"), sequence="mode_sequence"
    ),
    "link_obstacle": Scenario(
        "link_obstacle",
        goal=(0.35, 0.15, 0.0),
        obstacles=((0.12, 0.27, 0.03, 0.42),),
        duration=8.0,
        N=40,
    ),
}
"""Built-in scenarios. corridor: the point pusher's corridor (goal (0.5, 0.5, 0), 0.1 m
squares at (0.5, 0.62) and (0.5, 0.38) relative to the start). free: a push without
obstacles. link_obstacle: the free push with a 0.42 m tall post (6 cm square) under the
forearm's path, 10 cm from the slider's path: planned without the arm's clearances the
forearm (link5) enters it by 19 mm, with them the elbow swings round it. mode_sequence: the
point pusher's mode sequence (left face, then top face, the slider turned by 180 degrees in
place) with the tool carried round the corner between the faces."""


def scenario(name: str, **overrides) -> Scenario:
    """A built-in scenario with fields replaced (ProblemError on an unknown name)."""
    if name not in SCENARIOS:
        raise ProblemError(f"unknown scenario {name!r}; choose from {sorted(SCENARIOS)}")
    return replace(SCENARIOS[name], **overrides)


def check_reachable(sc: Scenario) -> None:
    """Refuse a goal outside the arm's pushing region (InfeasibleError saying why).

    The region is the annular sector REACH x BEARING about the base axis: with the tool
    vertical and its tip at the slider's mid-height the tip reaches 0.14-0.81 m, with a
    joint-limit margin of 0.5 rad or more only from 0.45 m out
    (docs/model_and_physics.md#arm-in-mujoco).
    """
    gx, gy, _ = sc.absolute_goal()
    r, b = float(np.hypot(gx, gy)), float(np.arctan2(gy, gx))
    if not (REACH[0] <= r <= REACH[1]):
        raise InfeasibleError(
            f"goal ({gx:.3f}, {gy:.3f}) is {r:.3f} m from the arm's base axis; the arm pushes "
            f"between {REACH[0]} and {REACH[1]} m"
        )
    if not (BEARING[0] <= b <= BEARING[1]):
        raise InfeasibleError(
            f"goal ({gx:.3f}, {gy:.3f}) lies at a bearing of {np.degrees(b):.0f} deg; the arm "
            f"pushes between {np.degrees(BEARING[0]):.0f} and {np.degrees(BEARING[1]):.0f} deg"
        )


def random_scenarios(n: int = 20, seed: int = 0, n_obstacles: int = 2) -> list[Scenario]:
    """Seeded random pushes with goals inside the region and random square obstacles.

    Goals: radius and bearing uniform in REACH x BEARING, heading uniform in [-pi/4, pi/4],
    at least 0.15 m from the start; the face whose normal points most towards the goal; a
    duration of 10 s, or 20 s per metre for goals farther than 0.5 m (5 cm/s on average).
    Obstacles: 0.1 m tall squares of half side 0.03-0.05 m, uniform in the box spanned by
    start and goal (widened by 0.1 m), kept 0.04 m (Coal) from the slider at start and goal
    and from the tool's start (the slider's footprint 5 cm behind the pushed face).
    """
    from tasks.pushing import FACES, PushingScene, face, footprint_distance, square

    par = PushingScene().params
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        while True:
            r, b = rng.uniform(*REACH), rng.uniform(*BEARING)
            g = np.array([r * np.cos(b), r * np.sin(b)]) - np.array(START[:2])
            if np.linalg.norm(g) >= 0.15:
                break
        goal = (float(g[0]), float(g[1]), float(rng.uniform(-np.pi / 4, np.pi / 4)))
        lo, hi = np.minimum(0, g) - 0.1, np.maximum(0, g) + 0.1
        best = max(FACES, key=lambda f: float(np.dot(face(f, par).n, g)))
        obs = []
        while len(obs) < n_obstacles:
            c, h = rng.uniform(lo, hi), float(rng.uniform(0.03, 0.05))
            ob = square(float(c[0]), float(c[1]), h)
            tool = -(par.half_x + 0.05) * face(best, par).n  # the tool's start, 5 cm out
            if all(footprint_distance(p, par.half_x, par.half_y, ob) >= 0.04
                   for p in ((0.0, 0.0, 0.0), goal, (*tool, 0.0))):  # fmt: skip
                obs.append((float(c[0]), float(c[1]), h, 0.1))
        dur = max(10.0, 20.0 * float(np.linalg.norm(g)))  # at most 5 cm/s on average
        out.append(Scenario(f"random_{seed}_{i}", goal=goal, obstacles=tuple(obs), faces=(best,),
                            duration=dur))  # fmt: skip
    return out
