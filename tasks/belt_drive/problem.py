"""Belt-drive routing: quasi-static keypoint belt (complementarity) carried by two hands."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np

from tasks.belt_drive.identify import KeypointBeltParams, stretch_test
from tasks.belt_drive.scene import TABLE_Z, BeltLayout
from tasks.belt_drive.sim import build_model, spread_routing_path, trace_vertices
from toolkit.errors import InfeasibleError, ProblemError
from toolkit.geometry.audit import ClearanceReport, PoseTrack, audit_tracks
from toolkit.geometry.shapes import Obstacle, cylinder, sphere
from toolkit.problem import Problem

G = 9.81
#: Largest belt tension the plan may use [N] (the MuJoCo belt holds ~1 % stretch up to ~5 N).
F_MAX = 10.0
#: Hand speed bound [m/s] (the soft connect lags beyond ~0.5 m/s, REFERENCE.md).
V_MAX = 0.3
#: Hand acceleration bound per axis [m/s^2].
A_MAX = 3.0
#: Keypoint speed bound per axis [m/s] (quasi-static model: keeps keypoints from jumping).
V_KEY = 1.0
#: Radius of the hand sphere in the MJCF [m].
HAND_RADIUS = 0.008
#: Hands' clearance to the pulleys [m].
HAND_MARGIN = 0.005
#: Exponent of the hands' rounded-cylinder obstacles (12 contains the rim's inflation).
HAND_EXPONENT = 12
#: Clearance of the grasped strand over pulley 2 while it is carried over (model error) [m].
STRAND_MARGIN = 0.015
#: Height of the hands at release [m] (below pulley 2's flange).
RELEASE_Z = 0.015
#: Hands end at most this far beyond pulley 2's axis [m] (they pull the strand round it).
PULL_BACK = 0.005
#: Complementarity gaps are in cm (forces in keypoint weights) so both sides are O(1).
GAP_SCALE = 100.0
#: Phase durations [s]: "over" (subtask 1) and "wrap" (subtask 2).
DURATIONS = (1.2, 0.8)
#: Chord points (fractions) of the grasped strand kept out of pulley 2's core.
CHORD_POINTS = (0.25, 0.5, 0.75)


@dataclass
class BeltTask:
    """A built belt-routing problem and what is needed to solve, read and replay its plan.

    Attributes:
        problem: the two-phase problem ("over", "wrap").
        layout: scene layout.
        params: keypoint model identified from the MuJoCo belt.
        keypoint_vertices: belt vertex of each keypoint, in loop order; [0] and [hand_b] are
            held by the hands.
        grasp_vertices: vertices held by hand a and hand b.
        segment_length: rest length of each keypoint segment [m] (segment s joins keypoint s
            and s + 1).
        segment_stiffness: stiffness of each segment [N/m].
        keypoint_mass: mass of each free keypoint [kg].
        free: keypoint indices that are not held.
        guess: initial guess (per phase).
        signals: signal values (per phase).
    """

    problem: Problem
    layout: BeltLayout
    params: KeypointBeltParams
    keypoint_vertices: list[int]
    grasp_vertices: tuple[int, int]
    segment_length: np.ndarray
    segment_stiffness: np.ndarray
    keypoint_mass: np.ndarray
    free: list[int]
    guess: dict
    signals: dict

    @property
    def force_unit(self) -> float:
        """Unit of the planned forces: the weight of the heaviest free keypoint [N]."""
        return float(np.max(self.keypoint_mass)) * G


def keypoint_vertices(layout: BeltLayout, k: int = 5, step: int = 10) -> list[int]:
    """Keypoint vertices in loop order: k, k + step, ..., n - k, then vertex 0 (mid-strand).

    Hand a holds vertex k, hand b vertex n - k; the strand between them (through vertex 0) is
    the one that goes round pulley 2, so it gets its own keypoint at vertex 0.

    Raises:
        ProblemError: the spacing does not fit the belt.
    """
    n = layout.n_vertices
    if not 0 < k < n // 4 or (n - 2 * k) % step:
        raise ProblemError(f"grasp vertex {k} and step {step} do not fit {n} belt vertices")
    return list(range(k, n - k + 1, step)) + [0]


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


def rounded_cylinder_gap(p, center_xy, a: float, c: float, n: int = 4):
    """Approximate distance [m] of a point outside the shape (rho/a)^n + (z/c)^n <= 1.

    A smooth stand-in for a pulley's cylinder of radius a and height c standing on the table:
    ``a * (((rho/a)^n + (z/c)^n)^(1/n) - 1)`` (n even), >= 0 outside, exact on the z = 0 plane;
    a larger n hugs the cylinder's rim more closely.
    """
    dx, dy = p[0] - center_xy[0], p[1] - center_xy[1]
    r2 = (dx**2 + dy**2) / a**2
    z = (p[2] - TABLE_Z) / c
    return a * ((r2 ** (n // 2) + z**n + 1e-12) ** (1.0 / n) - 1.0)


def _flange_gap(p, layout: BeltLayout):
    """Approximate distance [m] of a belt keypoint from pulley 2's flange (an ellipsoid)."""
    a = layout.r2 + layout.flange_extra + layout.vertex_radius
    c = 0.5 * layout.flange_thickness + layout.vertex_radius
    zc = TABLE_Z + layout.pulley_height + 0.5 * layout.flange_thickness
    dx, dy, dz = p[0] - layout.x2, p[1] - layout.y2, p[2] - zc
    return c * (ca.sqrt((dx**2 + dy**2) / a**2 + dz**2 / c**2 + 1e-12) - 1.0)


def _shapes(layout: BeltLayout):
    """(centre, outer radius, core radius) of the pulleys and the flange-top height [m]."""
    top = layout.pulley_height + layout.flange_thickness
    out = [
        (layout.pulley1_xy, layout.r1 + layout.flange_extra, layout.r1),
        (layout.pulley2_xy, layout.r2 + layout.flange_extra, layout.r2),
    ]
    return out, top


def build(
    layout: BeltLayout,
    k: int = 5,
    step: int = 10,
    dt: float = 0.04,
    durations: tuple[float, float] = DURATIONS,
    check: bool = True,
) -> BeltTask:
    """Build the two-phase routing problem for a layout.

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
        layout: Scene layout (same numbers as the MJCF).
        k: Hand a holds vertex k, hand b vertex n - k.
        step: Vertices between keypoints on the long side of the belt.
        dt: Grid step [s].
        durations: Durations of the phases "over" and "wrap" [s].
        check: Run :func:`check_reach` first.

    Raises:
        InfeasibleError: The layout is out of the belt's reach (with ``check``).
    """
    n = layout.n_vertices
    params = stretch_test(layout, 8)
    if check:
        check_reach(layout, params)
    kv = keypoint_vertices(layout, k, step)
    K = len(kv)
    hb_i = K - 2  # keypoint held by hand b (vertex n - k); keypoint K-1 is vertex 0
    mid = K - 1
    edges = np.array([(kv[(s + 1) % K] - kv[s]) % n for s in range(K)], dtype=float)
    seg_len = params.belt_length * edges / n
    seg_k = params.axial_stiffness / seg_len
    mass_all = layout.belt_mass * 0.5 * (edges + np.roll(edges, 1)) / n
    free = [j for j in range(K) if j not in (0, hb_i)]
    nf = len(free)
    rv = layout.vertex_radius
    pulleys, top = _shapes(layout)
    c_belt = top + rv

    model = build_model(layout, ())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    p0 = data.flexvert_xpos[kv].copy()

    prob = Problem(f"belt_drive_{layout.name}")
    pk = prob.state("p", 3 * nf, initial=p0[free].ravel())
    ha = prob.state("hand_a", 3, initial=p0[0])
    hb = prob.state("hand_b", 3, initial=p0[hb_i])
    va = prob.state("vel_a", 3, initial=np.zeros(3))
    vb = prob.state("vel_b", 3, initial=np.zeros(3))
    vk = prob.control("v", 3 * nf, lb=-V_KEY, ub=V_KEY)
    aa = prob.control("acc_a", 3, lb=-A_MAX, ub=A_MAX)
    ab = prob.control("acc_b", 3, lb=-A_MAX, ub=A_MAX)
    # per-node lower bound on the strand middle's x (binding only at the end of "over")
    x_lo = prob.signal("mid_x_min", 1)

    def pos(j):
        if j == 0:
            return ha
        if j == hb_i:
            return hb
        i = free.index(j)
        return pk[3 * i : 3 * i + 3]

    W = float(np.max(mass_all[free])) * G  # force unit: a keypoint weight [N]
    for name, T in zip(("over", "wrap"), durations, strict=True):
        N = max(4, int(round(T / dt)))
        ph = prob.phase(name, N=N, duration=float(T))
        # forces in units of a keypoint weight W, gaps in cm: both sides of a pair are O(1)
        f_el = ph.algebraic(f"f_el_{name}", K, lb=0.0, ub=F_MAX / W)
        g_el = ph.algebraic(f"g_el_{name}", K, lb=0.0)
        f_z = ph.algebraic(f"f_z_{name}", nf, lb=0.0, ub=50.0 / W)
        g_z = ph.algebraic(f"g_z_{name}", nf, lb=0.0)
        f_n = ph.algebraic(f"f_n_{name}", 2 * nf, lb=0.0, ub=50.0 / W)
        g_n = ph.algebraic(f"g_n_{name}", 2 * nf, lb=0.0)
        forces = [ca.SX.zeros(3) for _ in range(K)]
        gaps = []
        for s in range(K):
            a, b = s, (s + 1) % K
            dvec = pos(b) - pos(a)
            dist = ca.sqrt(ca.sumsqr(dvec) + 1e-12)
            u = dvec / dist
            gaps.append(seg_len[s] + W * f_el[s] / seg_k[s] - dist)
            forces[a] += f_el[s] * u
            forces[b] -= f_el[s] * u
        ph.equation(g_el - GAP_SCALE * ca.vertcat(*gaps))
        ph.complementarity((f"f_el_{name}", "lower"), (f"g_el_{name}", "lower"))
        gz, gn, bal = [], [], []
        for i, j in enumerate(free):
            p = pos(j)
            fn = ca.vertcat(0, 0, f_z[i])
            gz.append(p[2] - TABLE_Z - rv)
            for q, (cxy, _, r_core) in enumerate(pulleys):
                g = rounded_cylinder_gap(p, cxy, r_core + rv, c_belt)
                grad = ca.gradient(g, p)
                fn += f_n[2 * i + q] * grad / ca.sqrt(ca.sumsqr(grad) + 1e-12)
                gn.append(g)
            bal.append(forces[j] + fn - ca.vertcat(0, 0, mass_all[j] * G / W))
        ph.equation(g_z - GAP_SCALE * ca.vertcat(*gz))
        ph.equation(g_n - GAP_SCALE * ca.vertcat(*gn))
        ph.equation(ca.vertcat(*bal))
        ph.complementarity((f"f_z_{name}", "lower"), (f"g_z_{name}", "lower"))
        ph.complementarity((f"f_n_{name}", "lower"), (f"g_n_{name}", "lower"))
        ph.ode("p", vk)
        ph.ode("hand_a", va)
        ph.ode("hand_b", vb)
        ph.ode("vel_a", aa)
        ph.ode("vel_b", ab)
        # hands: clear of both pulleys, above the table, speed-limited
        for cxy, a_out, _ in pulleys:
            for h in (ha, hb):
                # exponent 12 contains the pulley inflated by R + margin, rim included
                infl = HAND_RADIUS + HAND_MARGIN
                gh = rounded_cylinder_gap(h, cxy, a_out + infl, top + infl, n=HAND_EXPONENT)
                ph.constraint(gh, 0.0, np.inf)
        ph.constraint(ca.vertcat(ha[2], hb[2]) - TABLE_Z, rv, 0.3)
        ph.constraint(ca.vertcat(ca.sumsqr(va), ca.sumsqr(vb)), 0.0, V_MAX**2)
        # the grasped strand's chords stay out of pulley 2's core
        cxy2, a2_out, r2 = pulleys[1]
        pm = pos(mid)
        for end in (ha, hb):
            for f in CHORD_POINTS:
                pt = (1 - f) * end + f * pm
                ph.constraint(rounded_cylinder_gap(pt, cxy2, r2 + rv, c_belt), 0.0, np.inf)
        if name == "over":
            ph.constraint(
                rounded_cylinder_gap(pm, cxy2, a2_out + rv, c_belt), STRAND_MARGIN, np.inf
            )
        else:  # lowered beyond the flange: the strand's middle keeps out of it
            ph.constraint(_flange_gap(pm, layout), 0.0, np.inf)
        ph.constraint(pm[0] - x_lo, 0.0, np.inf)
        ph.running_cost(
            ca.sumsqr(ca.vertcat(aa, ab))
            + 10.0 * ca.sumsqr(vk) / nf
            + 1e-3 * W**2 * ca.sumsqr(f_el)
        )
    # subtask 2's goal: hands at rest on either side of pulley 2, low, not beyond its axis
    x2, y2 = layout.pulley2_xy
    prob.final_state(va, np.zeros(3))
    prob.final_state(vb, np.zeros(3))
    prob.terminal(ca.vertcat(ha[2], hb[2]) - TABLE_Z, [rv, rv], [RELEASE_Z, RELEASE_Z])
    prob.terminal(ca.vertcat(ha[0], hb[0]), [-np.inf, -np.inf], [x2 + PULL_BACK] * 2)
    prob.terminal(ca.vertcat(ha[1] - y2, y2 - hb[1]), [0.02, 0.02], [np.inf, np.inf])
    pm = pos(mid)
    prob.terminal(ca.vertcat(pm[0] - x2, pm[2] - TABLE_Z), [layout.r2, -np.inf],
                  [np.inf, layout.pulley_height])  # fmt: skip

    sig = {}
    for ph in prob.phases:
        lo = np.full(ph.N + 1, -1.0)
        if ph.name == "over":
            lo[-1] = x2 + pulleys[1][1] + rv + STRAND_MARGIN
        sig[ph.name] = lo[:, None]
    task = BeltTask(
        prob, layout, params, kv, (kv[0], kv[hb_i]), seg_len, seg_k, mass_all[free], free,
        {}, {"mid_x_min": sig},
    )  # fmt: skip
    task.guess = scripted_guess(task, dt)
    return task


def scripted_guess(task: BeltTask, dt: float) -> dict:
    """Initial guess: the hand-scripted routing, time-scaled to the phases, traced in MuJoCo.

    The hands follow the scripted path (its "over" part, up to the end of the carry beyond
    pulley 2, mapped onto phase "over", the rest onto "wrap"); keypoints are the MuJoCo belt
    vertices along it; forces and gaps are evaluated on those positions.
    """
    lay, prob = task.layout, task.problem
    ts, ps, release, grasp = spread_routing_path(lay, k=task.grasp_vertices[0], dt=0.01)
    if grasp != task.grasp_vertices:
        raise ProblemError(f"scripted grasp {grasp} != task grasp {task.grasp_vertices}")
    # end of the scripted carry = the sample farthest out in x (before lowering)
    i_over = int(np.argmax(ps[:, 0, 0]))
    t_over = ts[i_over]
    T1, T2 = (ph.duration for ph in prob.phases)

    # time map: plan time -> scripted time
    def to_script(t):
        return np.where(t <= T1, t / T1 * t_over, t_over + (t - T1) / T2 * (release - t_over))

    plan_t = np.concatenate(
        [
            np.linspace(0, T1, prob.phases[0].N + 1),
            T1 + np.linspace(0, T2, prob.phases[1].N + 1)[1:],
        ]
    )
    st = to_script(plan_t)
    hands = np.stack([np.stack([np.interp(st, ts, ps[:, h, j]) for j in range(3)], 1)
                      for h in range(2)], 1)  # fmt: skip
    trace = trace_vertices(lay, plan_t, hands, grasp, task.keypoint_vertices)
    free = task.free
    guess: dict = {"phases": {}}
    k0 = 0
    for ph in prob.phases:
        idx = np.arange(k0, k0 + ph.N + 1)
        h = ph.duration / ph.N
        tr = trace[idx]
        hv = np.gradient(hands[idx], h, axis=0)
        g = {
            "p": tr[:, free].reshape(len(idx), -1),
            "hand_a": hands[idx, 0],
            "hand_b": hands[idx, 1],
            "vel_a": hv[:, 0],
            "vel_b": hv[:, 1],
            "v": (np.diff(tr[:, free], axis=0) / h).reshape(ph.N, -1).clip(-V_KEY, V_KEY),
            "acc_a": (np.diff(hv[:, 0], axis=0) / h).clip(-A_MAX, A_MAX),
            "acc_b": (np.diff(hv[:, 1], axis=0) / h).clip(-A_MAX, A_MAX),
        }
        pts = tr[1:]
        kp = np.array(pts)
        kp[:, 0], kp[:, len(task.keypoint_vertices) - 2] = hands[idx[1:], 0], hands[idx[1:], 1]
        d = np.linalg.norm(np.roll(kp, -1, axis=1) - kp, axis=2)
        g[f"g_el_{ph.name}"] = GAP_SCALE * np.maximum(task.segment_length[None] - d, 0.0)
        g[f"f_el_{ph.name}"] = np.zeros_like(d)
        gz = kp[:, free, 2] - TABLE_Z - lay.vertex_radius
        g[f"g_z_{ph.name}"] = GAP_SCALE * np.maximum(gz, 0.0)
        m = task.keypoint_mass / task.keypoint_mass.max()
        g[f"f_z_{ph.name}"] = np.where(gz < 2e-3, m[None], 0.0)
        pulleys, top = _shapes(lay)
        gn = np.stack(
            [
                np.array(
                    [
                        [
                            float(rounded_cylinder_gap(kp[t, j], cxy, r + lay.vertex_radius,
                                                       top + lay.vertex_radius))
                            for cxy, _, r in pulleys
                        ]
                        for j in free
                    ]
                ).ravel()
                for t in range(len(kp))
            ]
        )  # fmt: skip
        g[f"g_n_{ph.name}"] = GAP_SCALE * np.maximum(gn, 0.0)
        g[f"f_n_{ph.name}"] = np.zeros_like(gn)
        guess["phases"][ph.name] = g
        k0 += ph.N
    return guess


def hand_path(plan) -> tuple[np.ndarray, np.ndarray]:
    """Node times [s] and hand positions (T, 2, 3) [m] of a plan."""
    return plan.t(), np.stack([plan.x("hand_a"), plan.x("hand_b")], axis=1)


def keypoint_path(task: BeltTask, plan) -> np.ndarray:
    """Keypoint positions (T, K, 3) [m] of a plan, in loop order (hands included)."""
    K = len(task.keypoint_vertices)
    p = plan.x("p").reshape(len(plan.t()), -1, 3)
    out = np.zeros((p.shape[0], K, 3))
    out[:, task.free] = p
    out[:, 0] = plan.x("hand_a")
    out[:, K - 2] = plan.x("hand_b")
    return out


def pulley_obstacles(layout: BeltLayout) -> list[Obstacle]:
    """Coal cylinders of the pulley cores and flanges at their MJCF poses."""
    h, ft, fe = layout.pulley_height, layout.flange_thickness, layout.flange_extra
    out = []
    for name, c, r in (
        ("pulley1", layout.pulley1_xy, layout.r1),
        ("pulley2", layout.pulley2_xy, layout.r2),
    ):
        out.append(Obstacle(f"{name}_core", cylinder(r, h), np.r_[c, TABLE_Z + h / 2]))
        out.append(Obstacle(f"{name}_flange", cylinder(r + fe, ft), np.r_[c, TABLE_Z + h + ft / 2]))
    return out


def audit_hands(layout: BeltLayout, times, hands, factor: int = 10) -> ClearanceReport:
    """Clearance of the two hand spheres to the pulleys, sampled ``factor`` x finer than times."""
    tracks = [
        PoseTrack(name, sphere(HAND_RADIUS), times=np.asarray(times), positions=hands[:, h])
        for h, name in enumerate(("hand_a", "hand_b"))
    ]
    return audit_tracks(tracks, pulley_obstacles(layout), times, factor)


def keypoint_agreement(task: BeltTask, times, keypoints, recording: dict) -> dict:
    """Distance [m] between the planned keypoints and their MuJoCo belt vertices over the plan.

    Args:
        task: The task (keypoint vertices).
        times: (T,) plan node times [s].
        keypoints: (T, K, 3) planned keypoints [m].
        recording: ``BeltReplayReport.recording`` of the replay of the same hand path.

    Returns:
        max/final distance of the grasped strand's middle keypoint, max distance over the other
        free keypoints (the slack long side), per-keypoint maxima [m].
    """
    names = recording["body_names"]
    rt, xpos = recording["times"], recording["xpos"]
    times = np.asarray(times, dtype=float)
    sim = np.stack(
        [
            np.stack(
                [np.interp(times, rt, xpos[:, names.index(f"belt_{v}"), j]) for j in range(3)], 1
            )
            for v in task.keypoint_vertices
        ],
        1,
    )
    err = np.linalg.norm(sim - keypoints, axis=2)
    others = [j for j in task.free if j != len(task.keypoint_vertices) - 1]
    return {
        "strand_middle_max_m": float(err[:, -1].max()),
        "strand_middle_final_m": float(err[-1, -1]),
        "long_side_max_m": float(err[:, others].max()),
        "per_keypoint_max_m": err.max(axis=0).tolist(),
        "keypoint_vertices": list(task.keypoint_vertices),
    }
