"""Planar 3-link arm reaching from A to B around two boxes with minimum joint-torque effort.

One source of truth: the task writes its obstacles into ``models/arm3/scene.xml`` through
``mujoco.MjSpec``; the planner's dynamics (``toolkit.robot``, Pinocchio -> casadi), its capsule
links and box obstacles, the clearance audit (Coal) and the MuJoCo replay are all read from that
one MJCF text. The links are capsules (MuJoCo's ``fromto`` capsules); obstacles are boxes tall
in z, so the problem is planar: the arm moves in z = 0.1 m and distances are in-plane.

Two obstacle formulations:

* ``"signed_distance"``: the exact capsule–rectangle signed distance
  (:func:`toolkit.geometry.capsule_box.capsule_box_2d`, pure casadi SX, equal to Coal's to
  ~1e-11 in separation and penetration), ``d >= margin`` per link, obstacle and node. SX keeps
  the NLP expandable with exact Hessians; the Coal callback (``Phase.external``) would force an
  MX graph and a zero-curvature Hessian for the same numbers.
* ``"polytope"``: each link's core segment (2 vertices) against the box corners (4) through the
  KKT conditions of the distance QP, ``dist >= radius + margin`` (PyRoboCOP style; 6 pairs per
  link–obstacle–node, solved through the complementarity homotopy).

Pairs that can never come within the margin (a box beyond a link's reach) are left out of the
NLP; the Coal clearance audit checks every pair.

Replay in MuJoCo: **planned torques fed forward plus a PD on the planned joint trajectory**,
scaled by MuJoCo's mass matrix (``toolkit.sim.torque_replay.replay_torques``). Torques, not position
targets, because the torques are what the planner optimised: a position servo would ignore
them and test only the kinematics. Pure open loop is not usable: the arm has no gravity or
stiffness to hold it, so the O(h) error of implicit Euler (h = 50 ms) integrates into a drift
(~14 cm at the end effector, measured). The PD term is small next to the feed-forward (< 1 N m
of 10) and is reported, so the check remains a check of the planned torques.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import mujoco
import numpy as np

from tasks.models import path as model_path
from toolkit.complementarity import Homotopy
from toolkit.errors import ProblemError
from toolkit.geometry.analytic import point_box_2d
from toolkit.geometry.capsule_box import capsule_box_2d
from toolkit.geometry.polytope import add_polytope_separation, kkt_point
from toolkit.geometry.shapes import Obstacle, bodies_from_robot, box, rot_z
from toolkit.problem import Problem
from toolkit.robot.model import Robot
from toolkit.sim.torque_replay import replay_torques
from toolkit.solve import SolveOptions

MODEL = model_path("arm3")
LINKS = ("link1", "link2", "link3")
EE = "ee"
FORMULATIONS = ("signed_distance", "polytope")
OBSTACLE_HEIGHT = 0.2  # full height [m] of the boxes (z from 0 to 0.2; the arm is at 0.1)
KP, KD = 900.0, 60.0  # replay PD gains [1/s²], [1/s], scaled by M(q): ω = 30 rad/s, ζ = 1


@dataclass(frozen=True)
class BoxSpec:
    """A box obstacle standing on the floor.

    Attributes:
        name: geom name in the MJCF.
        center: (x, y) of its centre [m].
        half: half side lengths (hx, hy) [m].
        yaw: rotation about z [rad].
    """

    name: str
    center: tuple[float, float]
    half: tuple[float, float]
    yaw: float = 0.0


@dataclass(frozen=True)
class ReachScenario:
    """A reach: start configuration, end-effector goal, obstacles and timing.

    Attributes:
        name: scenario name.
        q_start: start joint angles (3,) [rad] (the end effector starts at A = ee(q_start)).
        goal: end-effector goal B (x, y) [m], reached at rest.
        obstacles: the boxes.
        duration: motion time [s].
        N: grid intervals.
        margin: planned clearance between links and obstacles [m] (> 0).
        via: joint configurations [rad] the initial guess passes through, evenly spaced in
            time (a collision-free guess helps the polytope formulation most).
    """

    name: str
    q_start: tuple[float, float, float]
    goal: tuple[float, float]
    obstacles: tuple[BoxSpec, ...]
    duration: float = 2.0
    N: int = 40
    margin: float = 0.01
    via: tuple[tuple[float, float, float], ...] = ()


SCENARIOS = {
    "two_boxes": ReachScenario(
        name="two_boxes",
        q_start=(-0.9, 0.9, 0.6),
        goal=(0.35, 0.65),
        obstacles=(
            BoxSpec("obstacle_1", (0.62, 0.05), (0.07, 0.07)),
            BoxSpec("obstacle_2", (0.15, 0.42), (0.06, 0.06)),
        ),
        via=((-0.9, 0.55, 1.9), (-1.15, 2.2, 1.6)),
    ),
}


def scene_xml(scenario: ReachScenario, model: str | Path = MODEL) -> str:
    """The arm3 MJCF with the scenario's boxes added as static world geoms (MjSpec)."""
    spec = mujoco.MjSpec.from_file(str(model))
    for ob in scenario.obstacles:
        g = spec.worldbody.add_geom()
        g.name = ob.name
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = [ob.half[0], ob.half[1], OBSTACLE_HEIGHT / 2]
        g.pos = [ob.center[0], ob.center[1], OBSTACLE_HEIGHT / 2]
        g.quat = [np.cos(ob.yaw / 2), 0.0, 0.0, np.sin(ob.yaw / 2)]
        g.rgba = [0.85, 0.35, 0.25, 1.0]
    spec.compile()
    return spec.to_xml()


@dataclass
class LinkCapsule:
    """A link's capsule as MuJoCo compiled it: core end points in its body frame, radius.

    Attributes:
        name: geom (and body) name.
        p0: core start (3,) in the body frame [m].
        p1: core end (3,) in the body frame [m].
        radius: capsule radius [m].
    """

    name: str
    p0: np.ndarray
    p1: np.ndarray
    radius: float

    @property
    def length(self) -> float:
        """Core length [m]."""
        return float(np.linalg.norm(self.p1 - self.p0))


@dataclass
class ReachSetup:
    """Everything the planner, the audit and the replay share, read from one MJCF text.

    Attributes:
        scenario: the scenario.
        xml: MJCF text with the obstacles.
        robot: toolkit Robot (Pinocchio + casadi) of that text.
        mj_model: MuJoCo's compiled model of that text.
        links: link capsules (from MuJoCo's geoms).
        boxes: obstacle name -> (centre (2,) [m], yaw [rad], half extents (2,) [m]) from MuJoCo.
        obstacles: Coal obstacles for the audit (same boxes).
        bodies: Coal collision bodies of the links (from Pinocchio's collision model).
        tau_max: torque bound per joint [N m] (the motors' ctrlrange times gear).
        q_lo, q_hi: joint limits [rad].
    """

    scenario: ReachScenario
    xml: str
    robot: Robot
    mj_model: mujoco.MjModel
    links: list[LinkCapsule]
    boxes: dict[str, tuple[np.ndarray, float, np.ndarray]]
    obstacles: list[Obstacle]
    bodies: list = field(default_factory=list)
    tau_max: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_lo: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_hi: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def start_xy(self) -> np.ndarray:
        """End-effector start A (2,) [m]."""
        return np.asarray(self.robot.frame_position(EE, np.array(self.scenario.q_start)))[:2]

    def segments(self, q) -> list[tuple]:
        """World (x, y) end points of each link's capsule core at q (casadi or numpy)."""
        out = []
        for lk in self.links:
            p, R = self.robot.frame_position(lk.name, q), self.robot.frame_rotation(lk.name, q)
            a, b = p + R @ lk.p0, p + R @ lk.p1
            out.append((a[:2], b[:2]))
        return out

    def pairs(self) -> list[tuple[int, str]]:
        """(link index, obstacle name) pairs that can come within the margin of each other.

        A link's capsule core stays within its reach (the chain lengths up to its far end) of
        the first joint's axis; a box farther from that axis than reach + radius + margin can
        never violate the constraint, so the pair is left out of the NLP (the clearance audit
        still checks every pair).
        """
        origin = np.asarray(self.robot.frame_position(LINKS[0], np.zeros(3)))[:2]
        out, reach = [], 0.0
        for i, lk in enumerate(self.links):
            reach_i = reach + max(np.linalg.norm(lk.p0), np.linalg.norm(lk.p1))
            if i + 1 < len(self.links):
                nxt = self.robot.model.jointPlacements[i + 2].translation
                reach += float(np.linalg.norm(nxt))
            for name, (c, th, h) in self.boxes.items():
                far = float(point_box_2d(origin, c, th, h)) - reach_i - lk.radius
                if far <= self.scenario.margin:
                    out.append((i, name))
        return out

    def clearances(self, q) -> np.ndarray:
        """Signed distances [m] (links x obstacles, flattened) at a numeric q."""
        return np.array(
            [
                float(capsule_box_2d(a, b, lk.radius, c, th, h))
                for lk, (a, b) in zip(self.links, self.segments(np.asarray(q, float)), strict=True)
                for (c, th, h) in self.boxes.values()
            ]
        )


def _link_capsules(m: mujoco.MjModel) -> list[LinkCapsule]:
    links = []
    for name in LINKS:
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        if g < 0 or m.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE:
            raise ProblemError(f"reach: the model needs a capsule geom '{name}'")
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.geom_quat[g])
        axis = R.reshape(3, 3)[:, 2] * m.geom_size[g, 1]
        pos = np.array(m.geom_pos[g])
        links.append(LinkCapsule(name, pos - axis, pos + axis, float(m.geom_size[g, 0])))
    return links


def build(scenario: ReachScenario | str = "two_boxes") -> ReachSetup:
    """Write the scene and load the planner's and MuJoCo's models of it."""
    if isinstance(scenario, str):
        if scenario not in SCENARIOS:
            raise ProblemError(
                f"unknown reach scenario {scenario!r}; choose from {list(SCENARIOS)}"
            )
        scenario = SCENARIOS[scenario]
    if not scenario.margin > 0:
        raise ProblemError(f"reach: margin must be > 0 [m], got {scenario.margin}")
    xml = scene_xml(scenario)
    robot = Robot.from_mjcf(xml, base_dir=MODEL.parent)
    m = robot.mj_model
    boxes, obstacles = {}, []
    for ob in scenario.obstacles:
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, ob.name)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.geom_quat[g])
        yaw = float(np.arctan2(R[3], R[0]))
        c, h = np.array(m.geom_pos[g]), np.array(m.geom_size[g])
        boxes[ob.name] = (c[:2], yaw, h[:2])
        obstacles.append(Obstacle(ob.name, box(2 * h), c, rot_z(yaw)))
    tau = np.zeros(robot.nv)
    for a in range(m.nu):
        j = m.actuator_trnid[a, 0]
        tau[m.jnt_dofadr[j]] = float(
            np.max(np.abs(m.actuator_ctrlrange[a])) * m.actuator_gear[a, 0]
        )
    jr = np.array([m.jnt_range[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]
                   for j in ("j1", "j2", "j3")])  # fmt: skip
    return ReachSetup(
        scenario, xml, robot, m, _link_capsules(m), boxes, obstacles,
        bodies_from_robot(robot, list(LINKS)), tau, jr[:, 0], jr[:, 1],
    )  # fmt: skip


def goal_configuration(setup: ReachSetup, seed) -> np.ndarray:
    """Joint angles [rad] placing the end effector at the goal (damped Newton from a seed)."""
    q = np.array(seed, dtype=float)
    goal = np.asarray(setup.scenario.goal, dtype=float)
    for _ in range(100):
        err = goal - setup.robot.frame_position(EE, q)[:2]
        if np.linalg.norm(err) < 1e-12:
            break
        J = setup.robot.frame_jacobian(EE, q)[:2]
        q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(2), err), setup.q_lo,
                    setup.q_hi)  # fmt: skip
    return q


def guess_path(setup: ReachSetup) -> np.ndarray:
    """Initial guess (N+1, 3) [rad]: piecewise linear in joint space, start -> vias -> goal IK."""
    sc = setup.scenario
    pts = [np.asarray(sc.q_start, dtype=float), *(np.asarray(v, dtype=float) for v in sc.via)]
    pts.append(goal_configuration(setup, pts[-1]))
    knots = np.linspace(0.0, 1.0, len(pts))
    s = np.linspace(0.0, 1.0, sc.N + 1)
    P = np.array(pts)
    return np.column_stack([np.interp(s, knots, P[:, j]) for j in range(P.shape[1])])


def problem(
    setup: ReachSetup, formulation: str = "signed_distance", q_guess: np.ndarray | None = None
) -> tuple[Problem, dict]:
    """The minimum-effort reach as a Problem, and an initial guess for it.

    States q [rad], v [rad/s]; controls tau [N m]; implicit dynamics rnea(q, v, v̇) = tau
    (damping and armature included, as in MuJoCo); cost ∫ |tau|² dt; end effector at the goal
    at rest at the final time; obstacle avoidance in the chosen formulation.

    Args:
        setup: the scene and robot.
        formulation: "signed_distance" or "polytope".
        q_guess: (N+1, 3) joint path of the guess (default: through hand-picked waypoints),
            e.g. a signed-distance plan to start the polytope form from.

    Returns:
        (problem, guess) with guess a dict of trajectories for :func:`toolkit.solve.solve`.
    """
    if formulation not in FORMULATIONS:
        raise ProblemError(f"unknown formulation {formulation!r}; choose from {FORMULATIONS}")
    sc, robot = setup.scenario, setup.robot
    prob = Problem(f"reach_{sc.name}_{formulation}")
    q = prob.state("q", 3, lb=setup.q_lo, ub=setup.q_hi, initial=sc.q_start)
    v = prob.state("v", 3, lb=-20.0, ub=20.0, initial=np.zeros(3))
    tau = prob.control("tau", 3, lb=-setup.tau_max, ub=setup.tau_max)
    ph = prob.phase("reach", N=sc.N, duration=sc.duration)
    ph.ode(q, v)
    ph.dae(robot.rnea(q, v, prob.der(v)) - tau)
    ph.running_cost(ca.sumsqr(tau))
    # The third row (q3 within its limits) is inactive at the optimum; it was added to work
    # around an engine bug (since fixed) and kept because the measured figures were made with
    # it: without it Ipopt follows another path (96 instead of 40 iterations, another local
    # optimum of cost 0.369 instead of 0.363).
    ee = robot.frame_position(EE, q)
    goal = np.asarray(sc.goal, dtype=float)
    prob.terminal(ca.vertcat(ee[:2], q[2]), np.r_[goal, setup.q_lo[2]], np.r_[goal, setup.q_hi[2]])
    prob.final_state(v, np.zeros(3))
    qg = guess_path(setup) if q_guess is None else np.asarray(q_guess, dtype=float)
    guess = {"q": qg, "v": np.gradient(qg, sc.duration / sc.N, axis=0)}
    segs = setup.segments(q)
    pairs = setup.pairs()
    if formulation == "signed_distance":
        d = []
        for i, oname in pairs:
            (a, b), (c, th, h) = segs[i], setup.boxes[oname]
            d.append(capsule_box_2d(a, b, setup.links[i].radius, c, th, h))
        ph.path(sc.margin - ca.vertcat(*d))
        return prob, guess
    numeric = [setup.segments(qk) for qk in qg[1:]]
    obstacles = {ob.name: ob for ob in setup.obstacles}
    for i, oname in pairs:
        lk, (a, b) = setup.links[i], segs[i]
        # vertices relative to the box centre (distances are translation invariant; this keeps
        # the simplex multipliers lam of order |w| * size instead of |w| * |position|)
        c = setup.boxes[oname][0]
        V1 = ca.vertcat(ca.reshape(a - c, 1, 2), ca.reshape(b - c, 1, 2))
        V2 = np.unique(np.round(obstacles[oname].vertices()[:, :2], 12), axis=0) - c
        name = f"{lk.name}_{oname}"
        kkt = add_polytope_separation(ph, V1, V2, d_min=lk.radius + sc.margin, name=name)
        pts = [kkt_point(np.array(sg[i]) - c, V2, kkt.scale) for sg in numeric]
        for k in ("a", "nu", "lam", "dsq"):
            guess[f"reach_{name}_{k}"] = np.array([p[k] for p in pts])
    return prob, guess


def solve(
    setup: ReachSetup, formulation: str = "signed_distance", progress=None, warm_start: bool = True
):
    """Solve the reach in a formulation; return (plan, total solve time [s]).

    The polytope form is started from the signed-distance plan (its joint path, torques and
    the KKT points of that path) at δ = 1e-2 when ``warm_start`` is set: the separating-QP
    multipliers are then consistent from the first step and the homotopy needs ~100 Ipopt
    iterations instead of ~400 from the waypoint guess. The reported time includes the
    signed-distance solve.
    """
    from toolkit.solve import Solver

    if formulation == "polytope" and warm_start:
        sd_prob, sd_guess = problem(setup, "signed_distance")
        sd = Solver(sd_prob, solve_options("signed_distance")).solve(guess=sd_guess)
        if sd.success:
            prob, guess = problem(setup, "polytope", q_guess=sd.x("q"))
            guess["tau"] = sd.u("tau")
            plan = Solver(prob, solve_options("polytope", progress)).solve(
                guess=guess, delta_start=1e-2
            )
            plan.stats["warm_start_solve_time_s"] = sd.stats["solve_time_s"]
            return plan, plan.stats["solve_time_s"] + sd.stats["solve_time_s"]
    prob, guess = problem(setup, formulation)
    plan = Solver(prob, solve_options(formulation, progress)).solve(guess=guess)
    return plan, plan.stats["solve_time_s"]


def solve_options(formulation: str, progress=None) -> SolveOptions:
    """Solver settings per formulation (measured on this machine, see the module docs).

    The polytope form uses the summed relaxation per time step (2b) from δ = 1e-2 with warm-
    started multipliers: from δ = 1 (2a, cold) it needed ~4x the time and often stalled.
    """
    if formulation == "polytope":
        return SolveOptions(
            reformulation="per_step",
            homotopy=Homotopy(delta0=1e-2, factor=0.1),
            warm_start_duals=True,
            ipopt={"max_iter": 500},
            progress=progress,
        )
    return SolveOptions(ipopt={"max_iter": 500}, progress=progress)


def ee_positions(m: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """End-effector site positions (K, 3) [m] of MuJoCo's kinematics for (K, nq) joints."""
    d = mujoco.MjData(m)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, EE)
    out = np.empty((len(qpos), 3))
    for k, qk in enumerate(np.asarray(qpos, dtype=float)):
        d.qpos[:] = qk
        mujoco.mj_kinematics(m, d)
        out[k] = d.site_xpos[site]
    return out


def replay(setup: ReachSetup, plan, kp: float = KP, kd: float = KD, settle: float = 0.0):
    """Replay a reach plan in MuJoCo (torques + PD on the plan) and measure it.

    Returns:
        (rollout, metrics): the :class:`toolkit.sim.torque_replay.TorqueRollout` and a dict with
        ``final_position_error_m`` (end effector vs the goal B at the plan's end),
        ``rms_position_error_m`` (end effector vs the planned end effector over time),
        ``max_penetration_m`` (MuJoCo geom distances links vs obstacles), ``min_distance_m``,
        ``contact_steps`` (steps with a link–obstacle contact), ``max_feedback_torque_nm``.
    """
    m = setup.mj_model
    watch = [(lk.name, ob.name) for lk in setup.links for ob in setup.scenario.obstacles]
    ro = replay_torques(m, plan.t(), plan.x("q"), plan.x("v"), plan.u("tau"), kp=kp, kd=kd,
                        settle=settle, watch=watch)  # fmt: skip
    ee_sim, ee_ref = ee_positions(m, ro.qpos), ee_positions(m, ro.q_ref)
    T = plan.t()[-1]
    k_end = int(round(T / m.opt.timestep))
    goal = np.asarray(setup.scenario.goal, dtype=float)
    sl = slice(0, k_end + 1)
    metrics = {
        "final_position_error_m": float(np.linalg.norm(ee_sim[k_end, :2] - goal)),
        "rms_position_error_m": float(
            np.sqrt(np.mean(np.sum((ee_sim[sl, :2] - ee_ref[sl, :2]) ** 2, axis=1)))
        ),
        "max_penetration_m": ro.max_penetration,
        "min_distance_m": ro.min_distance,
        "contact_steps": int(ro.contacts),
        "clipped_steps": int(ro.clipped_steps),
        "max_feedback_torque_nm": float(np.max(np.abs(ro.tau - ro.tau_ff)[sl])),
        "kp": kp,
        "kd": kd,
    }
    if settle > 0:
        metrics["settled_position_error_m"] = float(np.linalg.norm(ee_sim[-1, :2] - goal))
    return ro, metrics
