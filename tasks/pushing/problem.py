"""Pushing problem: quasi-static pushing, sticking/sliding complementarity, obstacles."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tasks.pushing.geometry import Face, face, footprint, footprint_distance
from tasks.pushing.guess import dilated_guess, guess_durations, straight_guess
from tasks.pushing.limit_surface import limit_surface_twist_sx
from tasks.pushing.model import PushingScene, SliderParams
from tasks.pushing.scenarios import Scenario
from toolkit.complementarity import Homotopy
from toolkit.errors import InfeasibleError, ProblemError
from toolkit.geometry.analytic import rot2
from toolkit.problem import Problem
from toolkit.solve import SolveOptions
from toolkit.task import TaskProblem

V_REF = 0.1
"""Slider speed [m/s] at which the planner's contact force equals f_max (force scale)."""


GOAL_ROWS = "goal"
"""Name of the terminal constraint on the final slider pose (x, y, θ) = the goal."""


def solve_options(progress=None, reformulation: str = "penalty") -> SolveOptions:
    """Solve options that suit the pushing problems (used by the scripts and benchmark).

    The penalty form (cost += sum a*b / delta) reaches the complementarity tolerance in one
    to three homotopy steps where the per-pair relaxation needs many more
    (``scripts/benchmark_mpcc.py``). Other Ipopt settings: ``solve_options().with_ipopt(...)``;
    :func:`tasks.pushing.solve.plan` changes the barrier update per attempt.

    Args:
        progress: Callable receiving one dict per homotopy step.
        reformulation: "penalty" (default), "per_pair" or "per_step".
    """
    return SolveOptions(reformulation=reformulation, homotopy=Homotopy(),
                        ipopt={"max_iter": 3000}, progress=progress)  # fmt: skip


def check_feasible(task: Scenario, params: SliderParams) -> None:
    """Refuse a start or goal whose footprint overlaps an obstacle (InfeasibleError)."""
    for what, pose in (("start", task.start), ("goal", task.goal)):
        for i, ob in enumerate(task.obstacles):
            d = footprint_distance(pose, params.half_x, params.half_y, ob)
            if d < task.margin:
                x, y = ob.position[:2]
                raise InfeasibleError(
                    f"the slider's {what} pose ({', '.join(f'{v:.3g}' for v in pose)}) is "
                    f"{d:.3f} m from obstacle {i} at ({x:.3g}, {y:.3g}) (needs >= "
                    f"{task.margin:g} m)"
                )


def _check_settings(task: Scenario, time_dilation: bool) -> None:
    if len(task.faces) < 1 or (task.duration is not None and len(task.faces) != 1):
        raise ProblemError("a fixed duration needs exactly one face; mode sequences are free")
    if task.duration is None and len(task.duration_bounds) != len(task.faces):
        raise ProblemError("give one (lo, hi) duration bound per face")
    if time_dilation and task.duration is not None:
        raise ProblemError("time_dilation needs free durations (task.duration None)")
    if task.phase_turns is not None and len(task.phase_turns) != len(task.faces):
        raise ProblemError("give one (lo, hi) heading-change bound per phase")


@dataclass
class _Vars:
    """The declared variables and numbers every phase uses."""

    xs: ca.SX
    s_of: dict
    turn: ca.SX | None
    fn: ca.SX
    ft: ca.SX
    dsp: ca.SX
    dsm: ca.SX
    gp: ca.SX
    gm: ca.SX
    seps: list
    sig: ca.SX | None
    clock: ca.SX | None
    horizon: ca.SX | None
    c: float
    mu: float
    reg: float


def _declare(prob: Problem, task: Scenario, params: SliderParams, dilation: bool) -> _Vars:
    """Declare states, controls, algebraics and constants (in the order the NLP depends on)."""
    c = params.c if task.c is None else float(task.c)
    mu = params.mu_pusher if task.mu_pusher is None else float(task.mu_pusher)
    mu = task.friction_margin * mu  # plan inside the cone: sticking that survives errors
    fmax = params.f_max
    # one state block [x, y, theta, s_face...]: the contact coordinate of each face used
    used = list(dict.fromkeys(task.faces))
    lims = [face(f, params).half_length - task.contact_margin for f in used]
    lb, ub = [-np.inf] * 3 + [-m for m in lims], [np.inf] * 3 + lims
    xs = prob.state(
        "x", 3 + len(used), lb=lb, ub=ub, initial=list(task.start) + [np.nan] * len(used)
    )
    turn = None
    if task.phase_turns is not None:
        turn = prob.state("turn", len(task.faces), initial=[0.0] * len(task.faces))
    flim = task.force_limit * fmax
    if dilation:
        flim *= max(hi for _, hi in task.duration_bounds)
    fn = prob.control("fn", 1, lb=0.0, ub=flim, guess=0.5 * fmax)
    ft = prob.control("ft", 1, lb=-flim, ub=flim, guess=0)
    big = 10.0 * task.v_max * (flim / (task.force_limit * fmax))
    dsp = prob.algebraic("dsp", 1, lb=0.0, ub=big, guess=0.0)
    dsm = prob.algebraic("dsm", 1, lb=0.0, ub=big, guess=0.0)
    gp = prob.algebraic("gp", 1, lb=0.0, ub=np.inf, guess=mu * 0.5 * fmax)
    gm = prob.algebraic("gm", 1, lb=0.0, ub=np.inf, guess=mu * 0.5 * fmax)
    seps = [prob.algebraic(f"sep_{j}", 2) for j in range(len(task.obstacles))]
    reg = task.smoothing_scale
    if reg is None:
        reg = 0.01 if task.minimize_time else 1.0
    sig = clock = horizon = None
    if dilation:
        t_hi = max(hi for _, hi in task.duration_bounds)
        sig = prob.control("sig", 1, lb=1e-3, ub=t_hi, guess=guess_durations(task)[0])
        clock = prob.state("clock", len(task.faces), initial=[0.0] * len(task.faces))
    if task.horizon_constant and task.duration is not None:
        horizon = prob.constant("H", 1, value=task.duration)
    s_of = {f: xs[3 + i] for i, f in enumerate(used)}
    return _Vars(xs, s_of, turn, fn, ft, dsp, dsm, gp, gm, seps, sig, clock, horizon, c, mu, reg)


def _phase(prob: Problem, task: Scenario, v: _Vars, i: int, fc: Face, dilation: bool):
    """Create phase i with its duration (fixed, constant, free or dilated)."""
    n_ph = len(task.faces)
    dur = task.duration if task.duration is not None else task.duration_bounds[i]
    dur = v.horizon if v.horizon is not None else dur
    guess_T = None if task.duration is not None else float(np.mean(task.duration_bounds[i]))
    if guess_T is not None:
        guess_T = min(max(guess_T, 5.0 / n_ph), task.duration_bounds[i][1])
        guess_T = max(guess_T, task.duration_bounds[i][0])
    if dilation:
        dur, guess_T = 1.0, None
    return prob.phase(fc.name if n_ph > 1 else "push", N=task.N, duration=dur,
                      duration_guess=guess_T)  # fmt: skip


def _push_phase(prob, task: Scenario, params: SliderParams, v: _Vars, i: int, dilation: bool):
    """Phase i: quasi-static motion, friction complementarity, speed limit, cost, obstacles."""
    fc = face(task.faces[i], params)
    n_ph, r, fmax = len(task.faces), params.pusher_radius, params.f_max
    ph = _phase(prob, task, v, i, fc, dilation)
    q, s = v.xs[:3], v.s_of[fc.name]
    p = fc.center + s * fc.t
    f = v.fn * fc.n + v.ft * fc.t
    tw = (V_REF / fmax) * limit_surface_twist_sx(p, f, v.c)
    rot = rot2(q[2])
    sdot = (r * tw[2] if task.rolling else 0.0) + v.dsp - v.dsm
    srates = [sdot if g == fc.name else ca.SX(0) for g in v.s_of]
    ph.ode("x", ca.vertcat(rot @ tw[:2], tw[2], *srates))
    if v.turn is not None:
        ph.ode("turn", ca.vertcat(*[tw[2] if j == i else 0 for j in range(n_ph)]))
    dil = 1.0
    if dilation:  # forces and rates are per pseudo time: physical ones times sig
        dil = v.sig
        ph.ode("clock", ca.vertcat(*[v.sig if j == i else 0 for j in range(n_ph)]))
        lim = task.force_limit * fmax * v.sig
        ph.constraint(ca.vertcat(v.fn - lim, v.ft - lim, -v.ft - lim), -np.inf, 0.0)
    arm = p - r * fc.n
    cdot = rot @ (tw[:2] + tw[2] * ca.vertcat(-arm[1], arm[0]) + sdot * fc.t)
    ph.constraint(ca.sumsqr(cdot) - (dil * task.v_max) ** 2, -np.inf, 0.0)
    ph.equation(ca.vertcat(v.gp - (v.mu * v.fn - v.ft), v.gm - (v.mu * v.fn + v.ft)))
    ph.complementarity(("dsp", "lower"), ("gp", "lower"))
    ph.complementarity(("dsm", "lower"), ("gm", "lower"))
    ph.running_cost(v.reg * (
        1e-2 * (v.fn**2 + v.ft**2) / fmax**2 + 1.0 * (v.dsp + v.dsm) / task.v_max
        + 1e-1 * ca.sumsqr(cdot) / task.v_max**2
        + task.turn_weight * tw[2] ** 2 + task.offset_weight * (s / fc.half_length) ** 2
    ))  # fmt: skip
    _separation(ph, task, params, q, v.seps)
    return ph.T


def _separation(ph, task: Scenario, params: SliderParams, q, seps: list) -> None:
    """Keep the slider footprint and every obstacle on opposite sides of a line (per node)."""
    corners = _slider_corners(q, params)
    for ob, sep in zip(task.obstacles, seps, strict=True):
        nrm = ca.vertcat(ca.cos(sep[0]), ca.sin(sep[0]))
        mine = ca.vertcat(*[ca.dot(nrm, v_) - sep[1] for v_ in corners])
        theirs = ca.DM(footprint(ob)) @ nrm - sep[1]
        ph.constraint(mine, -np.inf, -task.margin / 2)
        ph.constraint(theirs, task.margin / 2, np.inf)


def _slider_corners(q, params: SliderParams) -> list:
    hx, hy = params.half_x, params.half_y
    rot = rot2(q[2])
    return [
        q[:2] + rot @ ca.DM([sx * hx, sy * hy]) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))
    ]


def _terminal(prob: Problem, task: Scenario, v: _Vars, durations: list, dilation: bool) -> None:
    """Goal pose, per-phase turn bounds, dilated clocks and the minimum-time objective."""
    prob.terminal(v.xs[:3], list(task.goal), name=GOAL_ROWS)
    free = np.full(len(v.s_of), np.inf)
    prob.terminal(v.xs[3:], -free, free, name="contact")  # the contact coordinates: free
    if v.turn is not None:
        lo, hi = np.array(task.phase_turns, dtype=float).T
        prob.terminal(v.turn, lo, hi)
    if dilation:
        lo, hi = np.array(task.duration_bounds, dtype=float).T
        prob.terminal(v.clock, lo, hi)
        durations = [v.clock[i] for i in range(len(task.faces))]
    if task.minimize_time:
        prob.terminal_cost(sum(durations))


def build_problem(
    task: Scenario, params: SliderParams, *, time_dilation: bool = False
) -> tuple[Problem, dict]:
    """Build the pushing Problem of a scenario for a slider described by `params`.

    Args:
        task: The scenario.
        params: Slider parameters of the planner.
        time_dilation: Free durations only. Each phase runs in a pseudo time of duration 1
            with a dilation dt/dtau = "sig" (a control, one value per interval) and the
            phase's physical time in the state "clock": the quasi-static model has no
            inertia, so only the rates scale. A uniform grid in physical time makes slow
            stretches of a minimum-time plan costly to remove (the whole grid must move);
            per-interval dilation removes that source of poor local optima. The plan's time
            axis is then pseudo time: :func:`tasks.pushing.solve.plan` uses it as a first
            stage and resamples it onto the physical-time problem.

    Returns:
        The problem and a guess dict for :func:`toolkit.solve.solve`.

    Raises:
        ProblemError: On inconsistent settings.
        InfeasibleError: If the start or goal footprint overlaps an obstacle.
    """
    _check_settings(task, time_dilation)
    check_feasible(task, params)
    prob = Problem(f"pusher_slider_{task.name}")
    v = _declare(prob, task, params, time_dilation)
    durations = [_push_phase(prob, task, params, v, i, time_dilation)
                 for i in range(len(task.faces))]  # fmt: skip
    _terminal(prob, task, v, durations, time_dilation)
    guess = dilated_guess(task, params) if time_dilation else straight_guess(task, params)
    return prob, guess


def build(scenario: Scenario, model: PushingScene) -> TaskProblem:
    """The task contract's builder: the physical-time problem, its guess and solve options.

    Solving it directly is the single-stage path; :func:`tasks.pushing.solve.plan` adds the
    time-dilated first stage for free durations and the retry.
    """
    prob, guess = build_problem(scenario, model.params)
    return TaskProblem(prob, guess=guess, solve_options=solve_options())
