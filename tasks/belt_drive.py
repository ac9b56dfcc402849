"""Belt-drive routing: keypoint belt model (complementarity) planned for a two-hand spread grasp."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np

from toolkit.belt_scene import BeltLayout
from toolkit.errors import InfeasibleError
from toolkit.problem import Problem
from toolkit.sim.belt import build_model, spread_routing_path, trace_vertices
from toolkit.sim.belt_identify import KeypointBeltParams, stretch_test

G = 9.81
#: Largest belt tension the plan may use [N] (the MuJoCo belt holds ~1 % stretch up to ~5 N).
F_MAX = 10.0
#: Hand speed bound [m/s] (the soft connect lags beyond ~0.5 m/s, REFERENCE.md).
V_MAX = 0.4
#: Hands' clearance to the pulley ellipsoids [m].
HAND_MARGIN = 0.005


@dataclass
class BeltTask:
    """A built belt-routing problem and what is needed to read and replay its plan."""

    problem: Problem
    layout: BeltLayout
    params: KeypointBeltParams
    keypoint_vertices: list[int]
    grasp_vertices: tuple[int, int]
    guess: dict
    goal: np.ndarray


def keypoint_vertices(layout: BeltLayout, n_keypoints: int, k: int) -> list[int]:
    """Belt vertex of each keypoint: every n/K vertices starting at the grasped vertex k."""
    step = layout.n_vertices // n_keypoints
    return [(k + step * j) % layout.n_vertices for j in range(n_keypoints)]


def check_reach(layout: BeltLayout, params: KeypointBeltParams) -> None:
    """Raise InfeasibleError if the belt is too short to go round both pulleys at all.

    Raises:
        InfeasibleError: The open-belt length at the retracted centre distance exceeds the
            identified belt length stretched by F_MAX.
    """
    need = layout.taut_length(float(np.hypot(layout.x2, layout.y2)))
    have = params.belt_length * (1.0 + F_MAX / params.axial_stiffness)
    if need > have:
        raise InfeasibleError(
            f"layout {layout.name!r}: a belt round both pulleys at centre distance "
            f"{np.hypot(layout.x2, layout.y2):.3f} m needs {need:.3f} m, the belt is "
            f"{params.belt_length:.3f} m ({have:.3f} m at {F_MAX} N): pulleys too far apart"
        )


def _ellipsoid_gap(p, c_xy, a, c):
    """Dimensionless gap ((x-cx)^2+(y-cy)^2)/a^2 + z^2/c^2 - 1 (>= 0 outside)."""
    dx, dy = p[0] - c_xy[0], p[1] - c_xy[1]
    return (dx**2 + dy**2) / a**2 + p[2] ** 2 / c**2 - 1.0


def build(
    layout: BeltLayout, n_keypoints: int = 8, k: int = 5, dt: float = 0.04, check: bool = True
) -> BeltTask:
    """Build the two-phase routing problem for a layout.

    Phase "over" (subtask 1) carries the spread loop over pulley 2; phase "wrap" (subtask 2)
    lowers it beyond pulley 2 and pulls it back against the far side, where the hands release.
    Keypoints 0 and K-1 are held by the two hands (kinematic, velocity-controlled); the others
    are point masses under gravity, one-sided damped springs
    ``0 <= F ⊥ F/k + L0 - d - (c/k) d' >= 0``, table contact ``0 <= Fz ⊥ z - r_v >= 0`` and
    pulley contact ``0 <= Fn ⊥ g_i(p) >= 0`` with each pulley an ellipsoid g_i. The hands and
    the mid-point between them avoid the pulley ellipsoids (path constraints).

    Args:
        layout: Scene layout (same numbers as the MJCF).
        n_keypoints: Keypoints K of the belt (must divide the vertex count).
        k: Grasped vertices are k and n - k.
        dt: Grid step [s].
        check: Run :func:`check_reach` first.

    Raises:
        InfeasibleError: The layout is out of the belt's reach (with ``check``).
    """
    params = stretch_test(layout, n_keypoints)
    if check:
        check_reach(layout, params)
    n = layout.n_vertices
    kv = keypoint_vertices(layout, n_keypoints, k)
    if kv[-1] != n - k:
        raise InfeasibleError(f"keypoints {kv} do not include the second grasp vertex {n - k}")
    grasp = (k, n - k)
    ts, ps, release, _ = spread_routing_path(layout, k=k, dt=dt)
    model = build_model(layout, ())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    p0 = data.flexvert_xpos[kv].copy()
    trace = trace_vertices(layout, ts, ps, grasp, kv)

    K, m, L0 = n_keypoints, params.mass, params.rest_length
    ks, cs = params.stiffness, params.damping
    rv = layout.vertex_radius
    top = layout.pulley_height + layout.flange_thickness
    pulleys = [
        (layout.pulley1_xy, layout.r1 + layout.flange_extra + rv),
        (layout.pulley2_xy, layout.r2 + layout.flange_extra + rv),
    ]
    c_top = top + rv
    free = list(range(1, K - 1))
    nf = len(free)

    prob = Problem(f"belt_drive_{layout.name}")
    pk = prob.state("p", 3 * nf, initial=p0[free].ravel())
    vk = prob.state("v", 3 * nf, initial=np.zeros(3 * nf))
    ha = prob.state("hand_a", 3, initial=p0[0])
    hb = prob.state("hand_b", 3, initial=p0[-1])
    wa = prob.control("w_a", 3, lb=-V_MAX, ub=V_MAX)
    wb = prob.control("w_b", 3, lb=-V_MAX, ub=V_MAX)
    goal = prob.signal("goal", 6)

    def pos(j):
        if j == 0:
            return ha
        if j == K - 1:
            return hb
        i = free.index(j)
        return pk[3 * i : 3 * i + 3]

    def vel(j):
        if j == 0:
            return wa
        if j == K - 1:
            return wb
        i = free.index(j)
        return vk[3 * i : 3 * i + 3]

    t_over = float(np.interp(0.62, [0, 1], [0, release]))
    phases = [("over", t_over), ("wrap", release - t_over)]
    for name, T in phases:
        N = max(4, int(round(T / dt)))
        ph = prob.phase(name, N=N, duration=N * dt)
        f_el = ph.algebraic(f"f_el_{name}", K, lb=0.0, ub=F_MAX)
        f_z = ph.algebraic(f"f_z_{name}", nf, lb=0.0, ub=50.0)
        f_n = ph.algebraic(f"f_n_{name}", 2 * nf, lb=0.0, ub=50.0)
        forces = [ca.SX.zeros(3) for _ in range(K)]
        gaps = []
        for s in range(K):
            a, b = s, (s + 1) % K
            dvec = pos(b) - pos(a)
            dist = ca.sqrt(ca.sumsqr(dvec) + 1e-10)
            u = dvec / dist
            ddot = ca.dot(u, vel(b) - vel(a))
            gaps.append(f_el[s] / ks + L0 - dist - (cs / ks) * ddot)
            forces[a] += f_el[s] * u
            forces[b] -= f_el[s] * u
        ph.complementarity(f_el, ca.vertcat(*gaps))
        gz, gn = [], []
        acc = []
        for i, j in enumerate(free):
            p = pos(j)
            fz = ca.vertcat(0, 0, f_z[i])
            fn = ca.SX.zeros(3)
            gz.append(p[2] - rv)
            for q, (cxy, a_rad) in enumerate(pulleys):
                g = _ellipsoid_gap(p, cxy, a_rad, c_top)
                grad = ca.gradient(g, p)
                fn += f_n[2 * i + q] * grad / ca.sqrt(ca.sumsqr(grad) + 1e-12)
                gn.append(g)
            acc.append(m * prob.der(vk)[3 * i : 3 * i + 3] - (forces[j] + fz + fn - [0, 0, m * G]))
        ph.complementarity(f_z, ca.vertcat(*gz))
        ph.complementarity(f_n, ca.vertcat(*gn))
        ph.ode("p", vk)
        ph.dae(ca.vertcat(*acc))
        ph.ode("hand_a", wa)
        ph.ode("hand_b", wb)
        mid = 0.5 * (ha + hb)
        for cxy, a_rad in pulleys:
            for h in (ha, hb, mid):
                gh = _ellipsoid_gap(h, cxy, a_rad + HAND_MARGIN, c_top + HAND_MARGIN)
                ph.constraint(gh, 0.0, np.inf)
        ph.constraint(ca.vertcat(ha[2], hb[2]), rv, 0.3)
        err = ca.vertcat(ha, hb) - goal
        ph.running_cost(
            1000.0 * ca.sumsqr(err)
            + 10.0 * ca.sumsqr(vk) / nf
            + 1e-2 * ca.sumsqr(ca.vertcat(wa, wb))
        )
    # (a terminal cost, not prob.final_state: toolkit.transcription's default guess compares
    # terminal expressions with every state by ca.is_equal, which asserts on unequal sizes)
    prob.terminal_cost(1e4 * ca.sumsqr(ca.vertcat(ha, hb) - ps[-1].ravel()))

    # guesses and goal signals from the MuJoCo trace of the scripted path, resampled per phase
    guess_t = np.concatenate([[0.0], np.cumsum([ph.duration for ph in prob.phases])])
    guess = {"phases": {}}
    goals = {}
    for idx, ph in enumerate(prob.phases):
        tn = np.linspace(guess_t[idx], guess_t[idx + 1], ph.N + 1)
        tr = np.stack(
            [np.stack([np.interp(tn, ts, trace[:, v, j]) for j in range(3)], 1) for v in range(K)],
            1,
        )
        hand = np.stack(
            [np.stack([np.interp(tn, ts, ps[:, h, j]) for j in range(3)], 1) for h in range(2)], 1
        )
        vel_tr = np.gradient(tr, tn, axis=0)
        guess["phases"][ph.name] = {
            "p": tr[:, free].reshape(len(tn), -1),
            "v": vel_tr[:, free].reshape(len(tn), -1),
            "hand_a": hand[:, 0],
            "hand_b": hand[:, 1],
            "w_a": np.gradient(hand[:, 0], tn, axis=0)[1:].clip(-V_MAX, V_MAX),
            "w_b": np.gradient(hand[:, 1], tn, axis=0)[1:].clip(-V_MAX, V_MAX),
        }
        goals[ph.name] = np.tile(hand[-1].ravel(), (len(tn), 1))
    return BeltTask(prob, layout, params, kv, grasp, guess, goals)
