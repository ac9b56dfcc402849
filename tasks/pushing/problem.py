"""Pusher-slider task: quasi-static pushing, sticking/sliding complementarity, obstacles."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from tasks.pushing.scene import (
    Obstacle,
    PushingScene,
    SliderParams,
    box_vertices,
    polygon_distance,
)
from toolkit.errors import InfeasibleError, ProblemError
from toolkit.geometry.analytic import rot2
from toolkit.problem import Problem

FACES = ("left", "right", "top", "bottom")
V_REF = 0.1
"""Slider speed [m/s] at which the planner's contact force equals f_max (force scale)."""


@dataclass(frozen=True)
class Face:
    """A pushed face in the slider frame: inward normal n, tangent t = z x n, centre, half size."""

    name: str
    n: np.ndarray
    t: np.ndarray
    center: np.ndarray
    half_length: float


def face(name: str, params: SliderParams) -> Face:
    """Return the geometry of a slider face ("left", "right", "top" or "bottom")."""
    hx, hy = params.half_x, params.half_y
    table = {
        "left": ((1.0, 0.0), (-hx, 0.0), hy),
        "right": ((-1.0, 0.0), (hx, 0.0), hy),
        "bottom": ((0.0, 1.0), (0.0, -hy), hx),
        "top": ((0.0, -1.0), (0.0, hy), hx),
    }
    if name not in table:
        raise ProblemError(f"unknown face {name!r}; choose from {FACES}")
    n, c, half = table[name]
    n = np.array(n)
    return Face(name, n, np.array([-n[1], n[0]]), np.array(c), half)


@dataclass
class PushTask:
    """A pushing problem: where to go, around what, with which faces and limits.

    Attributes:
        name: Scenario name.
        goal: Goal slider pose (x, y, theta) [m, m, rad]; the start is `start`.
        start: Initial slider pose [m, m, rad].
        obstacles: Square/box obstacles (also added to the MuJoCo scene).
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
    meta: dict = field(default_factory=dict)

    def scene(self, **kwargs) -> PushingScene:
        """Return the MuJoCo scene with this task's obstacles (kwargs go to PushingScene)."""
        return PushingScene(obstacles=self.obstacles, **kwargs)


SCENARIOS = {
    "straight": PushTask("straight", goal=(0.3, 0.0, 0.0), N=60, duration=6.0),
    "slipping": PushTask("slipping", goal=(0.35, 0.15, 0.0), N=100, duration=10.0),
    "corridor": PushTask(
        "corridor",
        goal=(0.5, 0.5, 0.0),
        obstacles=(Obstacle(0.5, 0.62, 0.05), Obstacle(0.5, 0.38, 0.05)),
        N=100,
        duration=10.0,
    ),
    "min_time": PushTask(
        "min_time",
        goal=(0.45, 0.4, 1.5 * np.pi),
        obstacles=(Obstacle(0.30, 0.4, 0.03), Obstacle(0.55, 0.4, 0.03)),
        N=100,
        duration=None,
        duration_bounds=((2.0, 60.0),),
        minimize_time=True,
    ),
    "mode_sequence": PushTask(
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
"""Built-in scenarios after REFERENCE.md's table (min_time obstacles: 6 cm squares, chosen).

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


def scenario(name: str, **overrides) -> PushTask:
    """Return a built-in scenario, optionally with fields replaced."""
    if name not in SCENARIOS:
        raise ProblemError(f"unknown scenario {name!r}; choose from {sorted(SCENARIOS)}")
    return replace(SCENARIOS[name], **overrides)


def random_tasks(
    n: int = 20,
    seed: int = 0,
    half_size: float = 0.3,
    n_obstacles: int = 2,
    obstacle_half: tuple[float, float] = (0.03, 0.05),
    clearance: float = 0.03,
    duration: float = 10.0,
) -> list[PushTask]:
    """Seeded random pushing tasks: goals in a square around the start, random square obstacles.

    The goal position is uniform in the square of side 2 * half_size centred on the start
    (the origin), at least 0.1 m from it, and the goal heading uniform in [-pi, pi). Each
    obstacle is a square with a half size uniform in `obstacle_half`, centred in the same
    square and kept `clearance` away from the slider's footprint at the start and at the goal.

    Args:
        n: Number of tasks.
        seed: Seed of numpy's default generator.
        half_size: Half side of the goal square [m] (0.3: a 0.6 m square).
        n_obstacles: Obstacles per task.
        obstacle_half: Range of the obstacles' half sizes [m].
        clearance: Minimum obstacle distance to the start and goal footprints [m].
        duration: Fixed push duration [s].

    The pushed face is the one whose inward normal points most towards the goal (a goal
    behind the slider is pushed from its right face, not by turning it round).

    Returns:
        `n` single-face fixed-duration tasks named "random_<seed>_<i>".
    """
    par = PushingScene().params
    hx, hy = par.half_x, par.half_y
    rng = np.random.default_rng(seed)
    start = (0.0, 0.0, 0.0)
    tasks = []
    for i in range(n):
        while True:
            g = rng.uniform(-half_size, half_size, 2)
            if np.linalg.norm(g) >= 0.1:
                break
        goal = (float(g[0]), float(g[1]), float(rng.uniform(-np.pi, np.pi)))
        feet = [box_vertices(p, hx, hy) for p in (start, goal)]
        obs = []
        while len(obs) < n_obstacles:
            c = rng.uniform(-half_size, half_size, 2)
            ob = Obstacle(float(c[0]), float(c[1]), float(rng.uniform(*obstacle_half)))
            if all(polygon_distance(f, ob.vertices()) >= clearance for f in feet):
                obs.append(ob)
        # push on the face whose inward normal points most towards the goal (start frame)
        best = max(FACES, key=lambda f: float(np.dot(face(f, par).n, g)))
        tasks.append(PushTask(f"random_{seed}_{i}", goal=goal, start=start, faces=(best,),
                              obstacles=tuple(obs), duration=duration))  # fmt: skip
    return tasks


def check_feasible(task: PushTask, params: SliderParams) -> None:
    """Refuse a start or goal whose footprint overlaps an obstacle (InfeasibleError)."""
    for what, pose in (("start", task.start), ("goal", task.goal)):
        fp = box_vertices(pose, params.half_x, params.half_y)
        for i, ob in enumerate(task.obstacles):
            d = polygon_distance(fp, ob.vertices())
            if d < task.margin:
                raise InfeasibleError(
                    f"the slider's {what} pose {tuple(np.round(pose, 3))} is {d:.3f} m from "
                    f"obstacle {i} at ({ob.x}, {ob.y}) (needs >= {task.margin} m)"
                )


def build_problem(
    task: PushTask, params: SliderParams, *, time_dilation: bool = False
) -> tuple[Problem, dict]:
    """Build the pushing Problem of a task for a slider described by `params`.

    Args:
        task: The task.
        params: Slider parameters of the planner.
        time_dilation: Free durations only. Each phase runs in a pseudo time of duration 1
            with a dilation dt/dtau = "sig" (a control, one value per interval) and the
            phase's physical time in the state "clock": the quasi-static model has no
            inertia, so only the rates scale. A uniform grid in physical time makes slow
            stretches of a minimum-time plan costly to remove (the whole grid must move);
            per-interval dilation removes that source of poor local optima. The plan's time
            axis is then pseudo time: :func:`plan_push` uses it as a first stage and
            resamples it onto the physical-time problem.

    Returns:
        The problem and a guess dict for :func:`toolkit.solve.solve`.

    Raises:
        ProblemError: On inconsistent settings.
        InfeasibleError: If the start or goal footprint overlaps an obstacle.
    """
    if len(task.faces) < 1 or (task.duration is not None and len(task.faces) != 1):
        raise ProblemError("a fixed duration needs exactly one face; mode sequences are free")
    if task.duration is None and len(task.duration_bounds) != len(task.faces):
        raise ProblemError("give one (lo, hi) duration bound per face")
    if time_dilation and task.duration is not None:
        raise ProblemError("time_dilation needs free durations (task.duration None)")
    check_feasible(task, params)
    c = params.c if task.c is None else float(task.c)
    mu = params.mu_pusher if task.mu_pusher is None else float(task.mu_pusher)
    mu = task.friction_margin * mu  # plan inside the cone: sticking that survives errors
    r, fmax = params.pusher_radius, params.f_max
    k_ls = V_REF / fmax
    faces = [face(f, params) for f in task.faces]
    prob = Problem(f"pusher_slider_{task.name}")
    # one state block [x, y, theta, s_face...]: the contact coordinate of each face used
    used = list(dict.fromkeys(task.faces))
    lims = [face(f, params).half_length - task.contact_margin for f in used]
    nx = 3 + len(used)
    xs = prob.state(
        "x",
        nx,
        lb=[-np.inf] * 3 + [-m for m in lims],
        ub=[np.inf] * 3 + lims,
        initial=list(task.start) + [np.nan] * len(used),
    )
    turn = None
    if task.phase_turns is not None:
        if len(task.phase_turns) != len(task.faces):
            raise ProblemError("give one (lo, hi) heading-change bound per phase")
        turn = prob.state("turn", len(task.faces), initial=[0.0] * len(task.faces))
    q = xs[:3]
    s_of = {f: xs[3 + i] for i, f in enumerate(used)}
    flim = task.force_limit * fmax
    if time_dilation:
        flim *= max(hi for _, hi in task.duration_bounds)
    fn = prob.control("fn", 1, lb=0.0, ub=flim, guess=0.5 * fmax)
    ft = prob.control("ft", 1, lb=-flim, ub=flim, guess=0)
    big = 10.0 * task.v_max * (flim / (task.force_limit * fmax))
    dsp = prob.algebraic("dsp", 1, lb=0.0, ub=big, guess=0.0)
    dsm = prob.algebraic("dsm", 1, lb=0.0, ub=big, guess=0.0)
    gp = prob.algebraic("gp", 1, lb=0.0, ub=np.inf, guess=mu * 0.5 * fmax)
    gm = prob.algebraic("gm", 1, lb=0.0, ub=np.inf, guess=mu * 0.5 * fmax)
    seps = [prob.algebraic(f"sep_{j}", 2) for j in range(len(task.obstacles))]
    n_ph = len(faces)
    reg = task.smoothing_scale
    if reg is None:
        reg = 0.01 if task.minimize_time else 1.0
    durations = []
    if time_dilation:
        t_hi = max(hi for _, hi in task.duration_bounds)
        sig = prob.control("sig", 1, lb=1e-3, ub=t_hi, guess=_guess_durations(task)[0])
        clock = prob.state("clock", n_ph, initial=[0.0] * n_ph)
    horizon = None
    if task.horizon_constant and task.duration is not None:
        horizon = prob.constant("H", 1, value=task.duration)
    for i, fc in enumerate(faces):
        dur = task.duration if task.duration is not None else task.duration_bounds[i]
        dur = horizon if horizon is not None else dur
        guess_T = None if task.duration is not None else float(np.mean(task.duration_bounds[i]))
        if guess_T is not None:
            guess_T = min(max(guess_T, 5.0 / n_ph), task.duration_bounds[i][1])
            guess_T = max(guess_T, task.duration_bounds[i][0])
        name = fc.name if n_ph > 1 else "push"
        if time_dilation:
            dur, guess_T = 1.0, None
        ph = prob.phase(name, N=task.N, duration=dur, duration_guess=guess_T)
        durations.append(ph.T)
        s = s_of[fc.name]
        p = fc.center + s * fc.t
        f = fn * fc.n + ft * fc.t
        mom = p[0] * f[1] - p[1] * f[0]
        v = k_ls * ca.vertcat(f[0], f[1], mom / c**2)
        rot = rot2(q[2])
        sdot = (r * v[2] if task.rolling else 0.0) + dsp - dsm
        srates = [sdot if g == fc.name else ca.SX(0) for g in used]
        ph.ode("x", ca.vertcat(rot @ v[:2], v[2], *srates))
        if turn is not None:
            ph.ode("turn", ca.vertcat(*[v[2] if j == i else 0 for j in range(n_ph)]))
        dil = 1.0
        if time_dilation:  # forces and rates are per pseudo time: physical ones times sig
            dil = sig
            ph.ode("clock", ca.vertcat(*[sig if j == i else 0 for j in range(n_ph)]))
            lim = task.force_limit * fmax * sig
            ph.constraint(ca.vertcat(fn - lim, ft - lim, -ft - lim), -np.inf, 0.0)
        arm = p - r * fc.n
        cdot = rot @ (v[:2] + v[2] * ca.vertcat(-arm[1], arm[0]) + sdot * fc.t)
        ph.constraint(ca.sumsqr(cdot) - (dil * task.v_max) ** 2, -np.inf, 0.0)
        ph.equation(ca.vertcat(gp - (mu * fn - ft), gm - (mu * fn + ft)))
        ph.complementarity(("dsp", "lower"), ("gp", "lower"))
        ph.complementarity(("dsm", "lower"), ("gm", "lower"))
        ph.running_cost(reg * (
            1e-2 * (fn**2 + ft**2) / fmax**2 + 1.0 * (dsp + dsm) / task.v_max
            + 1e-1 * ca.sumsqr(cdot) / task.v_max**2
            + task.turn_weight * v[2] ** 2 + task.offset_weight * (s / fc.half_length) ** 2
        ))  # fmt: skip
        corners = _slider_corners(q, params)
        for ob, sep in zip(task.obstacles, seps, strict=True):
            nrm = ca.vertcat(ca.cos(sep[0]), ca.sin(sep[0]))
            mine = ca.vertcat(*[ca.dot(nrm, v_) - sep[1] for v_ in corners])
            theirs = ca.DM(ob.vertices()) @ nrm - sep[1]
            ph.constraint(mine, -np.inf, -task.margin / 2)
            ph.constraint(theirs, task.margin / 2, np.inf)
    free = [np.inf] * len(used)
    prob.terminal(xs, list(task.goal) + [-f for f in free], list(task.goal) + free)
    if turn is not None:
        lo, hi = np.array(task.phase_turns, dtype=float).T
        prob.terminal(turn, lo, hi)
    if time_dilation:
        lo, hi = np.array(task.duration_bounds, dtype=float).T
        prob.terminal(clock, lo, hi)
        durations = [clock[i] for i in range(n_ph)]
    if task.minimize_time:
        prob.terminal_cost(sum(durations))
    guess = _guess(task, params)
    if time_dilation:
        guess.pop("durations", None)
        tg = _guess_durations(task)
        k = np.arange(task.N * n_ph + 1)
        guess["clock"] = np.column_stack(
            [np.clip(k - i * task.N, 0, task.N) / task.N * tg[i] for i in range(n_ph)]
        )
        guess["sig"] = np.repeat(tg, task.N)[:, None]
    return prob, guess


def _slider_corners(q, params: SliderParams) -> list:
    hx, hy = params.half_x, params.half_y
    rot = rot2(q[2])
    return [
        q[:2] + rot @ ca.DM([sx * hx, sy * hy]) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))
    ]


def separating_lines(path: np.ndarray, ob: Obstacle, params: SliderParams, n_dir: int = 72):
    """Per-node separating-line guess (angle [rad], offset [m]) between slider and obstacle.

    For each slider pose of `path` (rows x, y, theta), the direction among `n_dir` that
    separates the footprint from the obstacle best (largest gap, least overlap), with the
    line half way between them: the same parametrisation as the planner's `sep_<j>` variables.

    Args:
        path: Slider poses, shape (K, >= 3).
        ob: The obstacle.
        params: Slider size.
        n_dir: Number of candidate directions.

    Returns:
        Array (K, 2).
    """
    phi = np.linspace(-np.pi, np.pi, n_dir, endpoint=False)
    nrm = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    theirs = (ob.vertices() @ nrm.T).min(axis=0)
    out = np.zeros((len(path), 2))
    for k, q in enumerate(np.asarray(path, dtype=float)):
        mine = (box_vertices(tuple(q[:3]), params.half_x, params.half_y) @ nrm.T).max(axis=0)
        a = int(np.argmax(theirs - mine))
        out[k] = phi[a], 0.5 * (theirs[a] + mine[a])
    return out


def _guess(task: PushTask, params: SliderParams) -> dict:
    """Straight-line guess from start to goal; separating lines fitted to it node by node."""
    K = task.N * len(task.faces) + 1
    lam = np.linspace(0.0, 1.0, K)[:, None]
    q = (1 - lam) * np.array(task.start) + lam * np.array(task.goal)
    x = np.hstack([q, np.zeros((K, len(dict.fromkeys(task.faces))))])
    guess = {"x": x, "fn": np.full((K - 1, 1), 0.5 * params.f_max)}
    for j, ob in enumerate(task.obstacles):
        guess[f"sep_{j}"] = separating_lines(q[1:], ob, params)
    if task.phase_turns is not None:
        n_ph = len(task.faces)
        turn = np.zeros((K, n_ph))
        for i in range(n_ph):  # heading change within phase i: 0 before it, held after it
            d = q[:, 2] - q[i * task.N, 2]
            d[: i * task.N] = 0.0
            d[(i + 1) * task.N :] = d[(i + 1) * task.N]
            turn[:, i] = d
        guess["turn"] = turn
    if task.duration is None:
        guess["durations"] = dict(zip(_phase_names(task), _guess_durations(task), strict=True))
    return guess


def _guess_durations(task: PushTask) -> list[float]:
    """Guess of free phase durations [s]: 10 s in all, within each phase's bounds."""
    n = len(task.faces)
    return [float(np.clip(10.0 / n, *b)) for b in task.duration_bounds]


def _phase_names(task: PushTask) -> list[str]:
    return list(task.faces) if len(task.faces) > 1 else ["push"]


def pusher_reference(
    plan, task: PushTask, params: SliderParams, relocation_speed: float = 0.05, standoff=0.02
):
    """Turn a plan into the world-frame pusher path MuJoCo should follow.

    The pusher centre is the planned contact point moved out by the pusher radius along the
    face normal (the contact point already includes the rolling term of the plan). Between
    phases on different faces, the pusher backs off by `standoff`, goes round the corner and
    comes in on the next face while the slider rests (adjacent faces only).

    Args:
        plan: A solved plan of :func:`build_problem` for this task.
        task: The task.
        params: The slider parameters the plan was made with.
        relocation_speed: Pusher speed during face changes [m/s].
        standoff: Distance from the face while changing faces [m].

    Returns:
        A :class:`tasks.pushing.replay.PushReference`.
    """
    from tasks.pushing.replay import PushReference

    used = list(dict.fromkeys(task.faces))
    r = params.pusher_radius
    thresh = 0.01 * params.f_max
    ts, poses, pushers, normals, contacts = [], [], [], [], []
    t0 = 0.0
    prev = None
    for ph, fname in zip(_phase_names(task), task.faces, strict=True):
        fc = face(fname, params)
        x = plan.x("x", ph)
        t = plan.t(ph) - plan.t(ph)[0]
        fn = plan.u("fn", ph)[:, 0]
        s = x[:, 3 + used.index(fname)]
        local = fc.center + s[:, None] * fc.t - r * fc.n
        if prev is not None:
            t0 = _relocate(prev, (x[0], local[0], fc), t0, relocation_speed, standoff,
                           ts, poses, pushers, normals, contacts)  # fmt: skip
        cth, sth = np.cos(x[:, 2]), np.sin(x[:, 2])
        world = x[:, :2] + np.column_stack(
            [cth * local[:, 0] - sth * local[:, 1], sth * local[:, 0] + cth * local[:, 1]]
        )
        nw = np.column_stack([cth * fc.n[0] - sth * fc.n[1], sth * fc.n[0] + cth * fc.n[1]])
        con = np.r_[fn > thresh, fn[-1] > thresh]
        start = 1 if ts else 0
        ts.append(t0 + t[start:])
        poses.append(x[start:, :3])
        pushers.append(world[start:])
        normals.append(nw[start:])
        contacts.append(con[start:])
        t0 += t[-1]
        prev = (x[-1], local[-1], fc)
    return PushReference(
        np.concatenate(ts), np.vstack(poses), np.vstack(pushers), np.vstack(normals),
        np.concatenate(contacts),
    )  # fmt: skip


def _relocate(prev, nxt, t0, speed, standoff, ts, poses, pushers, normals, contacts) -> float:
    """Append a pusher move from one face to an adjacent one, slider at rest; return new t0."""
    pose, a_local, fa = prev
    _, b_local, fb = nxt
    if abs(float(np.dot(fa.n, fb.n))) > 0.5:
        raise ProblemError(f"face change {fa.name} -> {fb.name}: only adjacent faces supported")
    a_out = a_local - standoff * fa.n
    b_out = b_local - standoff * fb.n
    corner = np.dot(a_out, fa.n) * fa.n + np.dot(b_out, fb.n) * fb.n
    way = [a_local, a_out, corner, b_out, b_local]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    rot = np.array([[c, -s], [s, c]])
    t = t0
    for p, q in zip(way[:-1], way[1:], strict=True):
        n_sub = 5
        dur = max(np.linalg.norm(q - p) / speed, 0.05)
        for k in range(1, n_sub + 1):
            t += dur / n_sub
            pt = p + (q - p) * k / n_sub
            ts.append(np.array([t]))
            poses.append(pose[None, :3])
            pushers.append((pose[:2] + rot @ pt)[None])
            normals.append(np.zeros((1, 2)))
            contacts.append(np.array([False]))
    # the first node of the next phase starts right after the approach
    return t
