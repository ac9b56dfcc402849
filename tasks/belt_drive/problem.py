"""Belt-drive routing problem: a quasi-static keypoint belt (complementarity), two hands."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import casadi as ca
import numpy as np

from tasks.belt_drive.checks import check_carry, check_model, check_reach, phase_durations
from tasks.belt_drive.constraints import chords, hands, release, strand
from tasks.belt_drive.geometry import belt_pulley_gap
from tasks.belt_drive.guess import geometric_guess, scripted_guess
from tasks.belt_drive.keypoints import KEYPOINT_STEP, KeypointBelt, keypoint_belt
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.path_guess import Frame
from tasks.belt_drive.scenarios import Scenario
from tasks.belt_drive.tuning import (
    A_MAX,
    DELTA_MIN,
    DT,
    DURATION_RANGE,
    F_CONTACT_MAX,
    F_MAX,
    GAP_SCALE,
    HAND_Z_MAX,
    MAX_ITER,
    STRAND_MARGIN,
    TOL,
    V_KEY,
    W_KEY_SPEED,
    W_TENSION,
)
from toolkit.complementarity import Homotopy
from toolkit.errors import ProblemError
from toolkit.problem import Problem
from toolkit.solve import SolveOptions
from toolkit.task import TaskProblem


def solve_options(max_iter: int = MAX_ITER) -> SolveOptions:
    """The options the belt plan is solved with (δ 1e-2 → DELTA_MIN by ×1e-4, dual warm starts).

    Two steps, 1e-2 and 1e-6: on the 0.2 s grid (keypoints every 14 vertices) the benchmark's
    median solve 1.25 / 1.18 s (seeds 0 / 1) against 1.43 / 1.36 s by ×0.01 (3 steps), 9 of 10
    routed on each seed both ways; by ×0.1 (5 steps, keypoints every 10 vertices) 2.4 / 2.5 s
    against 1.9 / 1.9 s by ×0.01. docs/belt_solve.md.
    """
    return SolveOptions(
        homotopy=Homotopy(delta0=1e-2, factor=1e-4, delta_min=DELTA_MIN, tol=TOL),
        # pinned: the plans were validated with Ipopt's monotone barrier update; "adaptive"
        # solved the nominal and far layouts faster but stalled on the near one
        ipopt={"max_iter": max_iter, "print_level": 0, "mu_strategy": "monotone"},
        warm_start_duals=True,
    )


#: Name of the last phase: the hands released, the tensioner seats the belt.
SEAT = "seat"
#: Duration of phase "seat" [s].
SEAT_DURATION = 1.0
#: Tensioner slide speed bound in the plan [m/s].
V_SLIDE = 0.5

#: How the initial guess can be made.
GUESSES = {"geometry": geometric_guess, "mujoco_trace": scripted_guess}


@dataclass
class _Vars:
    """The problem's variables; keypoint j's position is ``pos(j)``."""

    belt: KeypointBelt
    p: ca.SX
    hand_a: ca.SX
    hand_b: ca.SX
    vel_a: ca.SX
    vel_b: ca.SX
    v: ca.SX
    acc_a: ca.SX
    acc_b: ca.SX
    slide: ca.SX
    v_slide: ca.SX
    mid_x_min: ca.SX
    tension: ca.SX
    release: ca.SX

    def pos(self, j: int):
        if j == 0:
            return self.hand_a
        if j == self.belt.hand_b:
            return self.hand_b
        i = self.belt.free.index(j)
        return self.p[3 * i : 3 * i + 3]


def _declare(prob: Problem, model: BeltModel, belt: KeypointBelt) -> _Vars:
    """States (free keypoints, hands and their velocities), controls and the strand signal."""
    p0 = model.rest_vertices[belt.vertices]
    nf = len(belt.free)
    return _Vars(
        belt=belt,
        p=prob.state("p", 3 * nf, initial=p0[belt.free].ravel()),
        hand_a=prob.state("hand_a", 3, initial=p0[0]),
        hand_b=prob.state("hand_b", 3, initial=p0[belt.hand_b]),
        vel_a=prob.state("vel_a", 3, initial=np.zeros(3)),
        vel_b=prob.state("vel_b", 3, initial=np.zeros(3)),
        v=prob.control("v", 3 * nf, lb=-V_KEY, ub=V_KEY),
        acc_a=prob.control("acc_a", 3, lb=-A_MAX, ub=A_MAX),
        acc_b=prob.control("acc_b", 3, lb=-A_MAX, ub=A_MAX),
        slide=prob.state("slide", 1, initial=np.zeros(1)),
        v_slide=prob.control("v_slide", 1, lb=-V_SLIDE, ub=V_SLIDE),
        # per-node tensioner force [N] of phase "seat" (a ramp)
        tension=prob.signal("tension", 1),
        # 1 at the release (the last node of "wrap"), else 0
        release=prob.signal("release", 1),
        # per-node lower bound on the strand middle's x (binding only at the end of "over")
        mid_x_min=prob.signal("mid_x_min", 1),
    )


def _springs(ph, name: str, var: _Vars) -> tuple[list, ca.SX]:
    """Springs ``0 <= F_s ⊥ L_s + F_s / k_s - d_s >= 0``; (net force per keypoint, F)."""
    belt = var.belt
    W, K = belt.force_unit, belt.n
    f_el = ph.algebraic(f"f_el_{name}", K, lb=0.0, ub=F_MAX / W)
    g_el = ph.algebraic(f"g_el_{name}", K, lb=0.0)
    forces = [ca.SX.zeros(3) for _ in range(K)]
    gaps = []
    for s in range(K):
        a, b = s, (s + 1) % K
        dvec = var.pos(b) - var.pos(a)
        dist = ca.sqrt(ca.sumsqr(dvec) + 1e-12)
        u = dvec / dist
        gaps.append(belt.segment_length[s] + W * f_el[s] / belt.segment_stiffness[s] - dist)
        forces[a] += f_el[s] * u
        forces[b] -= f_el[s] * u
    ph.equation(g_el - GAP_SCALE * ca.vertcat(*gaps))
    ph.complementarity((f"f_el_{name}", "lower"), (f"g_el_{name}", "lower"))
    return forces, f_el


def _chord_contacts(ph, name: str, model: BeltModel, var: _Vars, forces: list, centers) -> list:
    """Contacts at the segments' midpoints ``0 <= f_c ⊥ gap(mid) >= 0``, half on each end.

    A taut keypoint polygon round a pulley wider than a segment's sagitta touches it with its
    chords, not only its corners: each midpoint contact pushes the segment out along the
    pulley's normal there, its two keypoints taking half each (added to ``forces``).

    Returns:
        Per segment, the contact force on it from each pulley (2 x (3,) SX) [keypoint weights].
    """
    belt = var.belt
    K = belt.n
    W = belt.force_unit
    f_c = ph.algebraic(f"f_c_{name}", 2 * K, lb=0.0, ub=F_CONTACT_MAX / W)
    g_c = ph.algebraic(f"g_c_{name}", 2 * K, lb=0.0)
    gaps, on = [], []
    for s in range(K):
        a, b = var.pos(s), var.pos((s + 1) % K)
        per = []
        for q, pulley in enumerate(model.pulleys):
            g = belt_pulley_gap(0.5 * (a + b), model, pulley, center=centers[q])
            grad = ca.gradient(g, a)  # half the gap's gradient at the midpoint
            per.append(f_c[2 * s + q] * grad / ca.sqrt(ca.sumsqr(grad) + 1e-12))
            forces[s] += 0.5 * per[-1]
            forces[(s + 1) % K] += 0.5 * per[-1]
            gaps.append(g)
        on.append(per)
    ph.equation(g_c - GAP_SCALE * ca.vertcat(*gaps))
    ph.complementarity((f"f_c_{name}", "lower"), (f"g_c_{name}", "lower"))
    return on


def _balance(
    ph, name: str, model: BeltModel, var: _Vars, forces: list, keys: list[int], slide=None
):
    """Table and pulley contacts (complementarity) and the force balance of keypoints ``keys``.

    Args:
        ph: The phase.
        name: Its name (suffix of the contact variables).
        model: The belt model.
        var: The problem's variables.
        forces: Net spring force on each keypoint [keypoint weights].
        keys: Keypoints that balance (the free ones; all once the hands let go).
        slide: Tensioner extension [m] (SX) moving pulley 2 along the line of centres, or None.

    Returns:
        Per key, the contact force on it from each pulley (2 x (3,) SX) [keypoint weights].
    """
    belt = var.belt
    W, nk = belt.force_unit, len(keys)
    f_z = ph.algebraic(f"f_z_{name}", nk, lb=0.0, ub=F_CONTACT_MAX / W)
    g_z = ph.algebraic(f"g_z_{name}", nk, lb=0.0)
    f_n = ph.algebraic(f"f_n_{name}", 2 * nk, lb=0.0, ub=F_CONTACT_MAX / W)
    g_n = ph.algebraic(f"g_n_{name}", 2 * nk, lb=0.0)
    centers = [model.pulleys[0].center, model.pulleys[1].center]
    if slide is not None:
        centers[1] = centers[1] + slide * Frame(model).eu
    gz, gn, bal, on = [], [], [], []
    for i, j in enumerate(keys):
        p = var.pos(j)
        fn = ca.vertcat(0, 0, f_z[i])
        gz.append(p[2] - model.table_z - model.vertex_radius)
        per = []
        for q, pulley in enumerate(model.pulleys):
            g = belt_pulley_gap(p, model, pulley, center=centers[q])
            grad = ca.gradient(g, p)
            per.append(f_n[2 * i + q] * grad / ca.sqrt(ca.sumsqr(grad) + 1e-12))
            fn += per[-1]
            gn.append(g)
        on.append(per)
        bal.append(forces[j] + fn - ca.vertcat(0, 0, belt.mass[j] * model.gravity / W))
    ph.equation(g_z - GAP_SCALE * ca.vertcat(*gz))
    ph.equation(g_n - GAP_SCALE * ca.vertcat(*gn))
    ph.equation(ca.vertcat(*bal))
    ph.complementarity((f"f_z_{name}", "lower"), (f"g_z_{name}", "lower"))
    ph.complementarity((f"f_n_{name}", "lower"), (f"g_n_{name}", "lower"))
    return on


def _phase(
    prob: Problem, name: str, T: float, free: bool, dt: float, model: BeltModel, var: _Vars
) -> None:
    """One phase: the quasi-static belt, the hands' double integrators, bounds and cost.

    A free duration lies in DURATION_RANGE times the guess ``T``; the grid has T / dt intervals.
    """
    N = max(4, int(round(T / dt)))
    lo, hi = DURATION_RANGE
    dur = (lo * T, hi * T) if free else float(T)
    ph = prob.phase(name, N=N, duration=dur, duration_guess=float(T) if free else None)
    # forces in units of a keypoint weight W, gaps in cm: both sides of a pair are O(1)
    forces, f_el = _springs(ph, name, var)
    belt = var.belt
    if name == SEAT:  # released: the hands' keypoints balance too; pulley 2 on the tensioner
        keys = sorted(belt.free + [0, belt.hand_b])
        eu = Frame(model).eu
        centers = [model.pulleys[0].center, model.pulleys[1].center + var.slide * eu]
        on = _chord_contacts(ph, name, model, var, forces, centers)
        on += _balance(ph, name, model, var, forces, keys, slide=var.slide)
        # the belt pushes pulley 2 back against the tensioner's force (along the slide)
        push = sum(ca.dot(f[1][:2], eu) for f in on) * belt.force_unit
        # at the end (signal ``tension`` > 0 only there) it equals the tensioner's force
        ph.constraint(push - var.tension - F_MAX * (var.tension <= 0), -np.inf, 0.0)
        ph.constraint(push - var.tension + F_MAX * (var.tension <= 0), 0.0, np.inf)
        ph.constraint(var.slide, 0.0, model.scenario.tensioner_travel)
        z = ca.vertcat(var.hand_a[2], var.hand_b[2]) - model.table_z
        ph.constraint(z, model.vertex_radius, HAND_Z_MAX)
    else:
        _balance(ph, name, model, var, forces, belt.free)
        hands(ph, model, var)
        strand(ph, name, model, var)
        release(ph, model, var)
        chords(ph, model, var)
        ph.constraint(var.slide, 0.0, 0.0)
    ph.ode("p", var.v)
    ph.ode("hand_a", var.vel_a)
    ph.ode("hand_b", var.vel_b)
    ph.ode("vel_a", var.acc_a)
    ph.ode("vel_b", var.acc_b)
    ph.ode("slide", var.v_slide)
    W, nf = belt.force_unit, len(belt.free)
    ph.running_cost(
        ca.sumsqr(ca.vertcat(var.acc_a, var.acc_b))
        + W_KEY_SPEED * ca.sumsqr(var.v) / nf
        + W_TENSION * W**2 * ca.sumsqr(f_el)
        + ca.sumsqr(var.v_slide)
    )


def _goal(prob: Problem, var: _Vars) -> None:
    """The belt ends at rest: the hands (or the keypoints they let go of) stop."""
    prob.final_state(var.vel_a, np.zeros(3))
    prob.final_state(var.vel_b, np.zeros(3))


def _signals(prob: Problem, model: BeltModel) -> dict:
    """The per-node signals of the phases.

    ``mid_x_min``: the strand middle ends phase "over" beyond pulley 2's flange; ``release``:
    1 at the last node of "wrap"; ``tension``: the tensioner force [N] at the end of "seat".
    """
    pulley2 = model.pulleys[1]
    sig, ten, rel = {}, {}, {}
    for ph in prob.phases:
        lo = np.full(ph.N + 1, -1.0)
        if ph.name == "over":
            lo[-1] = Frame(model).D + pulley2.flange_radius + model.vertex_radius
            lo[-1] += STRAND_MARGIN
        sig[ph.name] = lo[:, None]
        rel[ph.name] = np.zeros((ph.N + 1, 1))
        if ph.name == "wrap":
            rel[ph.name][-1] = 1.0
        ten[ph.name] = np.zeros((ph.N + 1, 1))
        if ph.name == SEAT:
            ten[ph.name][-1] = model.scenario.tensioner_force
    return {"mid_x_min": sig, "tension": ten, "release": rel}


@dataclass(frozen=True)
class RoutingStage:
    """Settings of the routing problem :func:`build_stage` builds (defaults: :func:`build`'s).

    Attributes:
        k: Hand a holds vertex k, hand b vertex n - k (None: the model's
            :func:`tasks.belt_drive.keypoints.grasp_offset`).
        step: Vertices between keypoints on the long side of the belt.
        dt: Grid step [s].
        durations: Durations (or, free, their guesses) of the phases "over" and "wrap" [s]
            (None: the model's :func:`phase_durations`).
        free_durations: The durations are decision variables within DURATION_RANGE times
            ``durations``.
        seat: Add phase "seat": the hands let go (their keypoints balance like the others) and
            the tensioner's force ramps up, pulley 2 sliding out, until the belt is seated
            (one problem of three phases; :func:`tasks.belt_drive.plan` solves the seat after
            the routing instead, :mod:`tasks.belt_drive.seat`).
        check: Run :func:`check_reach` and :func:`tasks.belt_drive.checks.check_carry` first.
        max_iter: Ipopt iterations per homotopy step.
        guess: ``"geometry"`` (from the layout alone, :func:`geometric_guess`) or
            ``"mujoco_trace"`` (the scripted routing traced in MuJoCo, :func:`scripted_guess`).

    Raises:
        ProblemError: An unknown guess or a grid step that is not a positive number.
    """

    k: int | None = None
    step: int = KEYPOINT_STEP
    dt: float = DT
    durations: tuple[float, float] | None = None
    free_durations: bool = True
    seat: bool = False
    check: bool = True
    max_iter: int = MAX_ITER
    guess: str = "geometry"

    def __post_init__(self) -> None:
        if self.guess not in GUESSES:
            raise ProblemError(
                f"belt_drive: unknown guess {self.guess!r}; choose from {sorted(GUESSES)}"
            )
        if not (isinstance(self.dt, numbers.Real) and math.isfinite(self.dt) and self.dt > 0):
            raise ProblemError(f"belt_drive: grid step dt must be > 0 [s], got {self.dt!r}")


def build(scenario: Scenario, model: BeltModel) -> TaskProblem:
    """The task contract's builder: the routing of :func:`build_stage` with default settings.

    Args:
        scenario: The scenario.
        model: ``load_model(scenario)``: the numbers of its MJCF and the keypoint belt.
    """
    return build_stage(scenario, model, RoutingStage())


def build_stage(scenario: Scenario, model: BeltModel, stage: RoutingStage) -> TaskProblem:
    """Build the two-phase routing problem for a scenario.

    Keypoints 0 and ``hand_b`` are held by the two hands (double integrators, acceleration
    controls). The other keypoints are quasi-static: at every node the forces on each balance,
    ``sum_s F_s u_s + f_z e_z + sum_q f_q n_q - m g e_z = 0``, with one-sided springs
    ``0 <= F_s ⊥ L_s + F_s / k_s - d_s >= 0``, table contact ``0 <= f_z ⊥ z - r_v >= 0`` and
    pulley contact ``0 <= f_q ⊥ gap_q(p) >= 0`` (each pulley a rounded bounding cylinder).
    A keypoint moves with a bounded velocity (a control) whose square is penalised: the
    least-motion choice among equilibria stands in for the table friction that keeps a slack
    belt where it lies. Phase "over" (subtask 1) must end with the grasped strand's middle
    keypoint beyond pulley 2, the strand clearing pulley 2 by STRAND_MARGIN on the way;
    phase "wrap" (subtask 2) ends with the hands at rest on either side of pulley 2, low and
    no farther out than its axis, so the strand wraps its far side; the hands then release.
    Directions are taken along and across the line of centres, so pulley 2 may stand anywhere.
    The durations are free within DURATION_RANGE of :func:`phase_durations` (the geometric
    hand path at V_GUESS); the initial guess comes from the layout alone by default.
    The hands keep HAND_MARGIN from both pulleys. The long side's segments keep their
    midpoints out of both pulleys (:func:`tasks.belt_drive.constraints.chords`): a segment
    through a pulley would let the keypoint belt reach farther than the real one.

    Args:
        scenario: The scenario.
        model: ``load_model(scenario)``: the numbers of its MJCF and the keypoint belt.
        stage: The routing's settings (grasp, grid, durations, seat phase, checks, guess).

    Raises:
        ProblemError: The model was not loaded for the scenario or k/step do not fit.
        InfeasibleError: The layout is out of the belt's reach, or the belt is too short to be
            carried over pulley 2 (with ``stage.check``).
    """
    st = stage
    check_model(scenario, model)
    if st.check:
        check_reach(model)
    belt = keypoint_belt(model, st.k, st.step)
    if st.check:
        check_carry(model, belt)
    prob = Problem(f"belt_drive_{scenario.name}")
    var = _declare(prob, model, belt)
    durations = phase_durations(model, belt) if st.durations is None else st.durations
    for name, T in zip(("over", "wrap"), durations, strict=True):
        _phase(prob, name, T, st.free_durations, st.dt, model, var)
    if st.seat:
        _phase(prob, SEAT, SEAT_DURATION, False, st.dt, model, var)
    _goal(prob, var)
    initial = GUESSES[st.guess](prob, model, belt)
    return TaskProblem(prob, initial, _signals(prob, model), solve_options(st.max_iter))
