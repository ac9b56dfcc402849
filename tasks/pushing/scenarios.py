"""Pushing scenarios: the frozen Scenario type, the built-in SCENARIOS and seeded random ones."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from tasks import scenario as task_scenario  # tasks/__init__ imports no task
from tasks.pushing.geometry import FACES, face, footprint_distance, square, squares
from toolkit.geometry.shapes import Obstacle


@dataclass(frozen=True)
class Scenario:
    """A pushing problem: where to go, around what, with which faces and limits.

    Attributes:
        name: Scenario name.
        goal: Goal slider pose (x, y, theta) [m, m, rad]; the start is `start`.
        start: Initial slider pose [m, m, rad].
        obstacles: Upright box obstacles (toolkit.geometry Obstacle; also added to the MuJoCo
            scene).
        faces: Pushed face per phase (one phase per face, in order).
        N: Grid intervals per phase.
        duration: Fixed duration [s] (one phase only), or None for free durations.
        duration_bounds: Bounds [s] of each phase's free duration.
        minimize_time: Objective = total duration (plus small regularisation).
        v_max: Pusher speed bound [m/s].
        force_limit: Bound on the normal force, in units of f_max [-].
        margin: Minimum slider-obstacle distance in the plan [m].
        contact_margin: Keep the contact point this far from the face ends [m].
        c: Limit-surface ratio [m] (None: from the scene's support points).
        mu_pusher: Pusher friction [-] (None: from the scene).
        rolling: Model the contact point rolling along the face by r * dtheta.
        friction_margin: The planner uses this fraction of mu [-], so that planned sticking
            is not on the cone's edge (where MuJoCo's first error makes it slide).
        turn_weight: Running cost weight on the slider's turn rate^2 [s^2/rad^2]: gentle
            turns keep the open-loop replay close (pushing is open-loop unstable).
        offset_weight: Running cost weight on (contact offset / half face length)^2.
        horizon_constant: With a fixed duration, make it the problem constant "H" so a
            receding-horizon controller can shrink it between solves without rebuilding.
        smoothing_scale: Factor on the whole running (smoothing) cost [-]; None: 1 for a
            fixed duration, 0.01 when minimising time, so that the turn-rate and contact-speed
            terms (which fall as 1/T) do not compete with the time and stretch T.
        phase_turns: Bounds (lo, hi) [rad] on the slider's heading change within each phase
            (one pair per face), or None; mode sequences use it to make every face do part of
            the turn.
        meta: Free-form notes carried along (not used by the planner).
    """

    name: str
    goal: tuple[float, float, float]
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    obstacles: tuple[Obstacle, ...] = ()
    faces: tuple[str, ...] = ("left",)
    N: int = 100
    duration: float | None = 10.0
    duration_bounds: tuple[tuple[float, float], ...] = ((1.0, 60.0),)
    minimize_time: bool = False
    v_max: float = 0.08
    force_limit: float = 2.0
    margin: float = 0.005
    contact_margin: float = 0.008
    c: float | None = None
    mu_pusher: float | None = None
    rolling: bool = True
    friction_margin: float = 1.0
    turn_weight: float = 10.0
    offset_weight: float = 1.0
    horizon_constant: bool = False
    smoothing_scale: float | None = None
    phase_turns: tuple[tuple[float, float], ...] | None = None
    meta: dict = field(default_factory=dict, compare=False)

    @property
    def phase_names(self) -> list[str]:
        """Names of the plan's phases: the faces of a mode sequence, else ["push"]."""
        return list(self.faces) if len(self.faces) > 1 else ["push"]


SCENARIOS = {
    "straight": Scenario("straight", goal=(0.3, 0.0, 0.0), N=60, duration=6.0),
    "slipping": Scenario("slipping", goal=(0.35, 0.15, 0.0), N=100, duration=10.0),
    "corridor": Scenario(
        "corridor",
        goal=(0.5, 0.5, 0.0),
        obstacles=squares([(0.5, 0.62, 0.05), (0.5, 0.38, 0.05)]),
        N=100,
        duration=10.0,
    ),
    "min_time": Scenario(
        "min_time",
        goal=(0.45, 0.4, 1.5 * np.pi),
        obstacles=squares([(0.30, 0.4, 0.03), (0.55, 0.4, 0.03)]),
        N=100,
        duration=None,
        duration_bounds=((2.0, 60.0),),
        minimize_time=True,
    ),
    "mode_sequence": Scenario(
        "mode_sequence",
        goal=(0.0, 0.0, -np.pi),
        faces=("left", "top"),
        N=100,
        duration=None,
        duration_bounds=((0.01, 100.0), (0.01, 200.0)),
        minimize_time=True,
        phase_turns=((-0.75 * np.pi, -0.25 * np.pi), (-0.75 * np.pi, -0.25 * np.pi)),
    ),
}
"""Built-in scenarios after the benchmark table of docs/model_and_physics.md (min_time
obstacles: 6 cm squares, chosen).

mode_sequence: the slider turns by 180 degrees back to its start position, pushed on the
left face, then on the top face. The turn is clockwise (goal heading -pi, the same pose as
+pi): a quasi-static push moves the slider along the contact force, which lies within the
friction cone (+-17 deg) about the face normal. Turning anticlockwise from 0 to pi, the left
face (normal at the heading) and then the top face (normal at heading - 90 deg) push the
slider only along directions within [-17, 107] deg in the world, a cone of 124 deg, so the
displacements cannot add up to zero: the top face can only carry the slider away from its
start, and the planner gives it the shortest allowed duration and turns 180 degrees with the
left face alone. Turning clockwise, the left face pushes within [-107, 17] deg and the top face
within [73, 197] deg, together more than a half plane, so both faces bring the slider back.
`phase_turns` also requires each face to turn the slider by 45 to 135 degrees (clockwise),
stating the intended split rather than leaving it to the optimiser; the optimum found turns 90
degrees per face and these bounds are not active there. A minimum duration would not do: a
phase can last long and do nothing.
"""


def scenario(name: str, **overrides) -> Scenario:
    """Return a built-in scenario, optionally with fields replaced.

    As :func:`tasks.scenario` (one implementation for every task).

    Raises:
        ProblemError: On an unknown scenario name or field (the message names them).
    """
    return task_scenario(sys.modules[__name__], name, **overrides)


def random_tasks(
    n: int = 20,
    seed: int = 0,
    half_size: float = 0.3,
    n_obstacles: int = 2,
    obstacle_half: tuple[float, float] = (0.03, 0.05),
    clearance: float = 0.03,
    duration: float = 10.0,
) -> list[Scenario]:
    """Seeded random pushing tasks: goals in a square around the start, random square obstacles.

    The goal position is uniform in the square of side 2 * half_size centred on the start
    (the origin), at least 0.1 m from it, and the goal heading uniform in [-pi, pi). Each
    obstacle is a square with a half size uniform in `obstacle_half`, centred in the same
    square and kept `clearance` away (Coal distance) from the slider's footprint at the start
    and at the goal. The pushed face is the one whose inward normal points most towards the
    goal (a goal behind the slider is pushed from its right face, not by turning it round).

    Args:
        n: Number of tasks.
        seed: Seed of numpy's default generator.
        half_size: Half side of the goal square [m] (0.3: a 0.6 m square).
        n_obstacles: Obstacles per task.
        obstacle_half: Range of the obstacles' half sizes [m].
        clearance: Minimum obstacle distance to the start and goal footprints [m].
        duration: Fixed push duration [s].

    Returns:
        `n` single-face fixed-duration scenarios named "random_<seed>_<i>".
    """
    from tasks.pushing.model import PushingScene

    par = PushingScene().params
    rng = np.random.default_rng(seed)
    start = (0.0, 0.0, 0.0)
    tasks = []
    for i in range(n):
        while True:
            g = rng.uniform(-half_size, half_size, 2)
            if np.linalg.norm(g) >= 0.1:
                break
        goal = (float(g[0]), float(g[1]), float(rng.uniform(-np.pi, np.pi)))
        obs = []
        while len(obs) < n_obstacles:
            c = rng.uniform(-half_size, half_size, 2)
            ob = square(float(c[0]), float(c[1]), float(rng.uniform(*obstacle_half)),
                        f"obstacle_{len(obs)}")  # fmt: skip
            if all(footprint_distance(p, par.half_x, par.half_y, ob) >= clearance
                   for p in (start, goal)):  # fmt: skip
                obs.append(ob)
        # push on the face whose inward normal points most towards the goal (start frame)
        best = max(FACES, key=lambda f: float(np.dot(face(f, par).n, g)))
        tasks.append(Scenario(f"random_{seed}_{i}", goal=goal, start=start, faces=(best,),
                              obstacles=tuple(obs), duration=duration))  # fmt: skip
    return tasks
