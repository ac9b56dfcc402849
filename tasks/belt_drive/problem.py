"""Belt-drive routing problem: a quasi-static keypoint belt (complementarity), two hands."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tasks.belt_drive.geometry import belt_pulley_gap, flange_gap, rounded_cylinder_gap
from tasks.belt_drive.guess import geometric_guess, scripted_guess
from tasks.belt_drive.keypoints import KEYPOINT_STEP, KeypointBelt, keypoint_belt
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.path_guess import Frame, phase_lengths
from tasks.belt_drive.scenarios import Scenario
from tasks.belt_drive.tuning import (
    A_MAX,
    CHORD_POINTS,
    DT,
    DURATION_RANGE,
    DURATIONS,
    F_CONTACT_MAX,
    F_MAX,
    GAP_SCALE,
    HAND_EXPONENT,
    HAND_MARGIN,
    HAND_Z_MAX,
    PULL_BACK,
    RELEASE_SPREAD,
    RELEASE_Z,
    STRAND_MARGIN,
    TOL,
    V_GUESS,
    V_KEY,
    V_MAX,
    W_KEY_SPEED,
    W_TENSION,
)
from toolkit.complementarity import Homotopy
from toolkit.errors import InfeasibleError, ProblemError
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.solve import SolveOptions
from toolkit.task import TaskProblem


def solve_options(max_iter: int = 400) -> SolveOptions:
    """The options the belt plan is solved with (δ 1e-2 → 1e-8, dual warm starts)."""
    return SolveOptions(
        homotopy=Homotopy(delta0=1e-2, factor=0.1, delta_min=1e-8, tol=TOL),
        # pinned: the plans were validated with Ipopt's monotone barrier update; "adaptive"
        # solved the nominal and far layouts faster but stalled on the near one
        ipopt={"max_iter": max_iter, "print_level": 0, "mu_strategy": "monotone"},
        warm_start_duals=True,
    )


def phase_durations(model: BeltModel, belt: KeypointBelt) -> tuple[float, float]:
    """Durations [s] of phases "over" and "wrap": the geometric hand path at V_GUESS on average.

    Never shorter than the DURATIONS the nominal layout was tuned with.
    """
    lengths = phase_lengths(model, belt)
    return tuple(max(d, ell / V_GUESS) for d, ell in zip(DURATIONS, lengths, strict=True))


def check_model(scenario: Scenario, model: BeltModel) -> None:
    """Raise ProblemError unless ``model`` was loaded for ``scenario``."""
    if not isinstance(model, BeltModel) or model.scenario != scenario:
        raise ProblemError(
            f"belt_drive: the model was not loaded for scenario {getattr(scenario, 'name', '?')!r}"
            " (use load_model(scenario))"
        )


def check_reach(model: BeltModel) -> None:
    """Raise InfeasibleError if the belt is too short to go round both pulleys at all.

    Raises:
        InfeasibleError: The open-belt length at the retracted centre distance exceeds the
            identified belt length stretched by F_MAX.
    """
    params, dist = model.keypoints, model.center_distance
    need = model.taut_length(dist)
    have = params.belt_length * (1.0 + F_MAX / params.axial_stiffness)
    if need > have:
        raise InfeasibleError(
            f"layout {model.scenario.name!r}: a belt round both pulleys at centre distance "
            f"{dist:.3f} m needs {need:.3f} m, the belt is "
            f"{params.belt_length:.3f} m ({have:.3f} m at {F_MAX} N): pulleys too far apart"
        )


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
    mid_x_min: ca.SX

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


def _balance(ph, name: str, model: BeltModel, var: _Vars, forces: list) -> None:
    """Table and pulley contacts (complementarity) and each free keypoint's force balance."""
    belt = var.belt
    W, nf = belt.force_unit, len(belt.free)
    f_z = ph.algebraic(f"f_z_{name}", nf, lb=0.0, ub=F_CONTACT_MAX / W)
    g_z = ph.algebraic(f"g_z_{name}", nf, lb=0.0)
    f_n = ph.algebraic(f"f_n_{name}", 2 * nf, lb=0.0, ub=F_CONTACT_MAX / W)
    g_n = ph.algebraic(f"g_n_{name}", 2 * nf, lb=0.0)
    gz, gn, bal = [], [], []
    for i, j in enumerate(belt.free):
        p = var.pos(j)
        fn = ca.vertcat(0, 0, f_z[i])
        gz.append(p[2] - model.table_z - model.vertex_radius)
        for q, pulley in enumerate(model.pulleys):
            g = belt_pulley_gap(p, model, pulley)
            grad = ca.gradient(g, p)
            fn += f_n[2 * i + q] * grad / ca.sqrt(ca.sumsqr(grad) + 1e-12)
            gn.append(g)
        bal.append(forces[j] + fn - ca.vertcat(0, 0, belt.mass[j] * model.gravity / W))
    ph.equation(g_z - GAP_SCALE * ca.vertcat(*gz))
    ph.equation(g_n - GAP_SCALE * ca.vertcat(*gn))
    ph.equation(ca.vertcat(*bal))
    ph.complementarity((f"f_z_{name}", "lower"), (f"g_z_{name}", "lower"))
    ph.complementarity((f"f_n_{name}", "lower"), (f"g_n_{name}", "lower"))


def _hands(ph, model: BeltModel, var: _Vars) -> None:
    """Hands: clear of both pulleys by HAND_MARGIN, above the table, speed-limited."""
    infl = model.hand_radius + HAND_MARGIN
    for pulley in model.pulleys:
        for h in (var.hand_a, var.hand_b):
            # exponent 12 contains the pulley inflated by R + margin, rim included
            a, c = pulley.flange_radius + infl, pulley.flange_top + infl
            gh = rounded_cylinder_gap(h, pulley.center, a, c, model.table_z, n=HAND_EXPONENT)
            ph.constraint(gh, 0.0, np.inf)
    z = ca.vertcat(var.hand_a[2], var.hand_b[2]) - model.table_z
    ph.constraint(z, model.vertex_radius, HAND_Z_MAX)
    ph.constraint(ca.vertcat(ca.sumsqr(var.vel_a), ca.sumsqr(var.vel_b)), 0.0, V_MAX**2)


def _strand(ph, name: str, model: BeltModel, var: _Vars) -> None:
    """The grasped strand: chords out of pulley 2's core, its middle over (or by) the flange."""
    pulley2 = model.pulleys[1]
    pm = var.pos(var.belt.middle)
    for end in (var.hand_a, var.hand_b):
        for f in CHORD_POINTS:
            pt = (1 - f) * end + f * pm
            ph.constraint(belt_pulley_gap(pt, model, pulley2), 0.0, np.inf)
    if name == "over":
        rv = model.vertex_radius
        a, c = pulley2.flange_radius + rv, pulley2.flange_top + rv
        gap = rounded_cylinder_gap(pm, pulley2.center, a, c, model.table_z)
        ph.constraint(gap, STRAND_MARGIN, np.inf)
    else:  # lowered beyond the flange: the strand's middle keeps out of it
        ph.constraint(flange_gap(pm, model, pulley2), 0.0, np.inf)
    fr = Frame(model)
    ph.constraint(ca.dot(pm[:2] - fr.origin, fr.eu) - var.mid_x_min, 0.0, np.inf)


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
    _balance(ph, name, model, var, forces)
    ph.ode("p", var.v)
    ph.ode("hand_a", var.vel_a)
    ph.ode("hand_b", var.vel_b)
    ph.ode("vel_a", var.acc_a)
    ph.ode("vel_b", var.acc_b)
    _hands(ph, model, var)
    _strand(ph, name, model, var)
    W, nf = var.belt.force_unit, len(var.belt.free)
    ph.running_cost(
        ca.sumsqr(ca.vertcat(var.acc_a, var.acc_b))
        + W_KEY_SPEED * ca.sumsqr(var.v) / nf
        + W_TENSION * W**2 * ca.sumsqr(f_el)
    )


def _goal(prob: Problem, model: BeltModel, var: _Vars) -> None:
    """Subtask 2's goal: hands at rest on either side of pulley 2, low, not beyond its axis."""
    pulley2, z0 = model.pulleys[1], model.table_z
    fr, c2 = Frame(model), pulley2.center
    ha, hb, rv = var.hand_a, var.hand_b, model.vertex_radius

    def u(p):  # along the line of centres from pulley 2's axis
        return ca.dot(p[:2] - c2, fr.eu)

    def w(p):  # across it
        return ca.dot(p[:2] - c2, fr.ew)

    prob.final_state(var.vel_a, np.zeros(3))
    prob.final_state(var.vel_b, np.zeros(3))
    prob.terminal(ca.vertcat(ha[2], hb[2]) - z0, [rv, rv], [RELEASE_Z, RELEASE_Z])
    prob.terminal(ca.vertcat(u(ha), u(hb)), [-np.inf, -np.inf], [PULL_BACK] * 2)
    prob.terminal(ca.vertcat(w(ha), -w(hb)), [RELEASE_SPREAD] * 2, [np.inf, np.inf])
    pm = var.pos(var.belt.middle)
    prob.terminal(ca.vertcat(u(pm), pm[2] - z0), [pulley2.radius, -np.inf],
                  [np.inf, pulley2.core_top])  # fmt: skip


def _signals(prob: Problem, model: BeltModel) -> dict:
    """``mid_x_min``: the strand middle ends phase "over" beyond pulley 2's flange."""
    pulley2 = model.pulleys[1]
    sig = {}
    for ph in prob.phases:
        lo = np.full(ph.N + 1, -1.0)
        if ph.name == "over":
            lo[-1] = Frame(model).D + pulley2.flange_radius + model.vertex_radius
            lo[-1] += STRAND_MARGIN
        sig[ph.name] = lo[:, None]
    return {"mid_x_min": sig}


def build(
    scenario: Scenario,
    model: BeltModel,
    k: int | None = None,
    step: int = KEYPOINT_STEP,
    dt: float = DT,
    durations: tuple[float, float] | None = None,
    free_durations: bool = True,
    check: bool = True,
    max_iter: int = 400,
    guess: str = "geometry",
) -> TaskProblem:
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
    The hands keep HAND_MARGIN from both pulleys.

    Args:
        scenario: The scenario.
        model: ``load_model(scenario)``: the numbers of its MJCF and the keypoint belt.
        k: Hand a holds vertex k, hand b vertex n - k (default: :func:`grasp_offset`).
        step: Vertices between keypoints on the long side of the belt.
        dt: Grid step [s].
        durations: Durations (or, free, their guesses) of the phases "over" and "wrap" [s]
            (default :func:`phase_durations`).
        free_durations: The durations are decision variables within DURATION_RANGE times
            ``durations``.
        check: Run :func:`check_reach` first.
        max_iter: Ipopt iterations per homotopy step.
        guess: ``"geometry"`` (from the layout alone, :func:`geometric_guess`) or
            ``"mujoco_trace"`` (the scripted routing traced in MuJoCo, :func:`scripted_guess`).

    Raises:
        ProblemError: The model was not loaded for the scenario, k/step do not fit, or an
            unknown guess.
        InfeasibleError: The layout is out of the belt's reach (with ``check``).
    """
    check_model(scenario, model)
    if guess not in GUESSES:
        raise ProblemError(f"belt_drive: unknown guess {guess!r}; choose from {sorted(GUESSES)}")
    if check:
        check_reach(model)
    belt = keypoint_belt(model, k, step)
    prob = Problem(f"belt_drive_{scenario.name}")
    var = _declare(prob, model, belt)
    if durations is None:
        durations = phase_durations(model, belt)
    for name, T in zip(("over", "wrap"), durations, strict=True):
        _phase(prob, name, T, free_durations, dt, model, var)
    _goal(prob, model, var)
    initial = GUESSES[guess](prob, model, belt)
    return TaskProblem(prob, initial, _signals(prob, model), solve_options(max_iter))


def plan(
    scenario: Scenario, model: BeltModel, max_iter: int = 400, guess: str = "geometry"
) -> Plan:
    """Build and solve the routing (homotopy from the initial guess); metadata for replay.

    Args:
        scenario: The scenario.
        model: ``load_model(scenario)``.
        max_iter: Ipopt iterations per homotopy step.
        guess: How the initial guess is made (``"geometry"`` or ``"mujoco_trace"``).

    Returns:
        The plan, ``meta`` holding the layout, keypoint model, keypoint and grasp vertices.

    Raises:
        InfeasibleError: The layout is out of the belt's reach (before any solve).
    """
    task = build(scenario, model, max_iter=max_iter, guess=guess)
    belt = keypoint_belt(model)
    result = task.solve()
    result.meta.update(
        task="belt_drive",
        guess=guess,
        layout=scenario.to_dict(),
        keypoint_params=model.keypoints.to_dict(),
        keypoint_vertices=belt.vertices,
        grasp_vertices=list(belt.grasp_vertices),
    )
    return result
