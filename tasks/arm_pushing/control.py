"""Controllers of the arm push: the joint plan open loop, and re-planning from MuJoCo's state."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from tasks.arm_pushing.clearance import (
    EXACT_BELOW,
    all_pairs,
    arm_bodies,
    bounding_sphere,
    distances,
    geom_poses,
    objects,
)
from tasks.arm_pushing.ik import ToolIK
from tasks.arm_pushing.model import TIP_SITE, TOOL_GEOMS, ArmPushingModel
from tasks.arm_pushing.path import joint_path
from tasks.arm_pushing.problem import push_task
from tasks.arm_pushing.scenarios import Scenario
from tasks.arm_pushing.sim import ArmCommand
from tasks.pushing import (
    PUSHER_GEOM,
    REPLAN_IPOPT_CAP,
    TABLE_GEOM,
    ClosedLoopOptions,
    PushMPC,
    SimState,
    footprint_distance,
    mpc_solve_options,
    square,
)
from tasks.pushing import Scenario as PushScenario
from tasks.pushing import closed_loop_defaults as pushing_closed_loop_defaults
from toolkit.geometry.distance import distance_request, query
from toolkit.plan import Plan

SPEED_SHARE = 0.25
"""Share of the joint speed limits the closed loop's joint references may use [-]."""
LINK_NEAR = 0.03
"""An obstacle an arm link passes this near [m] on the nominal joint path is grown for the
slider in the re-plans (:func:`replan_task`)."""
SLACK = 0.01
"""How much nearer than on the nominal plan a re-plan may bring the slider to such an
obstacle [m]."""
GUARD = 0.005
"""Smallest first-order distance of an arm geom to an obstacle or the table a joint step of
the closed loop may end at [m] (half the plan's margin: the guard leaves the plan alone)."""


def closed_loop_defaults() -> ClosedLoopOptions:
    """The arm's closed loop: the point pusher's, with its own grid, warm start and Ipopt.

    Every slider-level re-plan has 30 intervals (the arm's targets were measured without the
    point pusher's coarsening as the horizon shrinks), and each is warm started from the
    last one interpolated to the new time ("shifted"; from the previous solution as it is,
    the point pusher's choice, a random goal ended far off: docs/benchmarks). Its re-plans
    keep Ipopt's class defaults (only the iteration cap): without MUMPS's scaling pass (the
    point pusher's :data:`tasks.pushing.closed_loop_options.REPLAN_IPOPT`) 3 of the corridor's
    96 re-plans failed, untimed, where the defaults fail none.
    """
    solve = mpc_solve_options(ipopt=REPLAN_IPOPT_CAP)
    return pushing_closed_loop_defaults().changed(N=30, fewest_intervals=30, warm_start="shifted",
                                                  solve_options=solve)  # fmt: skip


class OpenLoop:
    """The joint plan as references: q, v at the nodes (linear), a and f per interval."""

    def __init__(self, plan: Plan, sc: Scenario, model: ArmPushingModel) -> None:
        path = joint_path(plan, sc, model)
        self.t, self.q, self.v, self.a, self.f = path.t, path.q, path.v, path.a, path.f

    def reference(self, t: float) -> ArmCommand:
        """The planned joint reference at time t [s] (the last node held after the end)."""
        if t >= self.t[-1]:
            zero = np.zeros(self.q.shape[1])
            return ArmCommand(self.q[-1], zero, zero, np.zeros(2))
        k = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 2))
        w = (t - self.t[k]) / (self.t[k + 1] - self.t[k])
        q = (1 - w) * self.q[k] + w * self.q[k + 1]
        return ArmCommand(q, self.v[k + 1], self.a[k], self.f[k])

    def __call__(self, st: SimState) -> ArmCommand:
        """Command at a control tick."""
        return self.reference(st.t)


@dataclass
class ArmCheck:
    """The arm's limits and clearances along re-planned tip paths (through the kinematics)."""

    min_clearance_m: list = field(default_factory=list)
    min_limit_margin_rad: list = field(default_factory=list)


class Avoidance:
    """Joint velocity moving arm geoms away from obstacles they come near (Coal, MuJoCo Jacobians).

    For every arm geom within ``active`` of an obstacle or the table, the joint velocity
    that opens its Coal distance d at the rate ``gain (active - d)``: along the gradient
    g = -n^T J_w1 (n the normal from the geom to the obstacle, J_w1 MuJoCo's point Jacobian
    at the geom's witness point), damped least squares g^T rate / (|g|^2 + damping^2); the
    contributions are summed. The damping keeps a pair the joints can hardly move apart
    (the base link beside a post: |g| ~ 1e-3 m/rad) from asking for tens of rad/s, which
    the speed limit then scaled the whole command down by, the tip's motion with it (the
    arm stalled 40-60 cm short of three random goals).

    Args:
        model: the model.
        active: distance below which a pair repels [m].
        gain: rate gain [1/s].
        damping: damping of the least squares [m/rad].
    """

    def __init__(self, model: ArmPushingModel, active: float = 0.05, gain: float = 20.0,
                 damping: float = 0.1) -> None:  # fmt: skip
        self.model, self.active, self.gain, self.damping = model, active, gain, damping
        self.m = model.robot.mj_model
        self.d = mujoco.MjData(self.m)
        self.bodies = {b.name: b for b in arm_bodies(model)}
        objs = objects(model)
        self.pairs = [(b, objs[p.other]) for p in all_pairs(model)
                      if p.other in objs and (b := p.body) in self.bodies]  # fmt: skip
        rod = int(self.m.geom_bodyid[self.m.geom("tool_rod").id])  # the tip rides on it
        self.body_of = {n: int(self.m.geom_bodyid[self.m.geom(n).id]) if n != PUSHER_GEOM
                        else rod for n in self.bodies}  # fmt: skip
        self.req = distance_request(1e-8)
        self._jp = np.zeros((3, self.m.nv))
        self._cache: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._names = list(dict.fromkeys(n for n, _ in self.pairs))
        # broad phase: bounding spheres of the arm geoms; the table by its top plane (z = 0)
        self._sphere = {n: bounding_sphere(self.bodies[n].shape) for n in self._names}
        self._radius = {id(ob): bounding_sphere(ob.shape)[1] for _, ob in self.pairs}

    def rows(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Distances d (k,) [m] and their gradients G (k, 7) [m/rad] of the near pairs at q.

        The pairs within ``active``; d + G dq is their first-order distance after a joint
        step dq (the last q's rows are kept: the controller asks twice per tick).
        """
        q = np.asarray(q, dtype=float)
        if self._cache is not None and np.array_equal(self._cache[0], q):
            return self._cache[1], self._cache[2]
        self.d.qpos[:] = q
        mujoco.mj_kinematics(self.m, self.d)
        mujoco.mj_comPos(self.m, self.d)  # mj_jac reads cdof
        poses = {n: (P[0], R[0]) for n, (P, R) in geom_poses(self.model, self._names, [q]).items()}
        dist, grad = [], []
        for name, ob in self.pairs:
            P, R = poses[name]
            c, rad = self._sphere[name]
            w = P + R @ c
            if ob.name == TABLE_GEOM:
                gap = w[2] - rad
            else:
                gap = np.linalg.norm(w - ob.position) - rad - self._radius[id(ob)]
            if gap >= self.active:
                continue
            r = query(self.bodies[name].shape, P, R, ob.shape, ob.position, ob.rotation,
                      self.req)  # fmt: skip
            if r.distance >= self.active:
                continue
            mujoco.mj_jac(self.m, self.d, self._jp, None, r.point1, self.body_of[name])
            dist.append(r.distance)
            grad.append(-r.normal @ self._jp)
        d, G = np.array(dist), np.array(grad).reshape(-1, self.m.nv)
        self._cache = (q.copy(), d, G)
        return d, G

    def __call__(self, q) -> np.ndarray:
        """Joint velocity [rad/s] away from the obstacles near the arm at q."""
        d, G = self.rows(q)
        out = np.zeros(self.m.nv)
        for dk, g in zip(d, G, strict=True):
            out += g * self.gain * (self.active - dk) / (g @ g + self.damping**2)
        return out

    def guard(self, q, dq, clearance: float = GUARD) -> np.ndarray:
        """A joint step dq [rad] changed least so that no near pair ends within ``clearance``.

        A hard constraint on the step (it takes precedence over the tool tip): the rows
        ``d + G dq >= clearance`` of :meth:`rows` that dq would violate are met by the
        smallest change of dq (least squares on the violated rows, twice, as meeting some
        may violate others).
        """
        d, G = self.rows(q)
        dq = np.asarray(dq, dtype=float).copy()
        for _ in range(2):
            short = clearance - (d + G @ dq)
            bad = short > 1e-9
            if not np.any(bad):
                break
            A = G[bad]
            dq += A.T @ np.linalg.solve(A @ A.T + 1e-9 * np.eye(len(A)), short[bad])
        return dq


def replan_task(sc: Scenario, model: ArmPushingModel, nominal: Plan) -> PushScenario:
    """The slider-level task of the re-plans: obstacles the arm passes near grown for the slider.

    The slider-level re-plans know nothing of the arm; left alone they drift the slider (and
    the tip with it) towards a tall post the forearm passes above, where no posture with the
    tool vertical clears it. So every obstacle some arm link (the tool excepted) comes within
    :data:`LINK_NEAR` of along the nominal joint path is grown, for the slider, by what keeps
    the slider at least its nominal distance from it less :data:`SLACK`: re-plans stay where
    the nominal joint path cleared it.
    """
    path = joint_path(nominal, sc, model)
    pairs = [p for p in all_pairs(model) if p.other in model.obstacle_names()
             and p.body not in TOOL_GEOMS and p.body != PUSHER_GEOM]  # fmt: skip
    near = {p.other for p, d in distances(model, path.q, path.x, pairs, LINK_NEAR).items()
            if d.min() < LINK_NEAR}  # fmt: skip
    par, rows = model.params, []
    for i, (x, y, h, _) in enumerate(sc.absolute_obstacles()):
        name = f"obstacle_{i}"
        if name in near:
            ob = square(x, y, h, name)
            gap = min(footprint_distance(xk, par.half_x, par.half_y, ob) for xk in path.x)
            h += max(0.0, gap - SLACK - sc.slider_margin)
        rows.append(square(x, y, h, name))
    return push_task(sc, obstacles=tuple(rows))


class ArmMPC:
    """Split re-planning: slider-level re-plans at 10 Hz, the arm through its kinematics.

    The slider-level push is re-planned by the point pusher's receding-horizon controller
    (:class:`tasks.pushing.PushMPC`: warm starts, time budget, fallback) from MuJoCo's slider
    pose and tip position, with the obstacles the arm passes near grown for the slider
    (:func:`replan_task`); the arm tracks the tip path through differential IK (tool
    vertical, null space pulled towards the nominal joint plan's posture at the same tip
    position, :meth:`posture`, and away from obstacles the arm comes near,
    :class:`Avoidance`) under computed torque, with the measured contact force as
    feed-forward. The arm's limits and clearances hold in every re-plan by construction:
    each joint step is guarded (:meth:`Avoidance.guard`: no arm geom ends within
    :data:`GUARD` of an obstacle or the table, to first order, before the tip follows its
    command) and clipped to the joint limits. Each new slider-level plan is also mapped to
    joint space along its nodes as the controller would follow it and audited (joint
    limits, Coal clearances of every arm geom, the slider included); the results are in
    :attr:`check` and the summary.
    """

    def __init__(self, sc: Scenario, model: ArmPushingModel, nominal: Plan,
                 options: ClosedLoopOptions | None = None,
                 on_tick: Callable[[float, dict], None] | None = None) -> None:  # fmt: skip
        self.sc, self.model = sc, model
        self.options = closed_loop_defaults() if options is None else options
        self.push = replan_task(sc, model, nominal)
        self.mpc = PushMPC(self.push, model.params, nominal, self.options, on_tick=on_tick)
        self.nominal = OpenLoop(nominal, sc, model)
        self.ik = ToolIK(model)
        self.q_ref = self.nominal.q[0].copy()
        self.check = ArmCheck()
        self._seen = None
        self._pairs = all_pairs(model)
        self.avoid = Avoidance(model)
        tips = [model.robot.frame_position(TIP_SITE, q) for q in self.nominal.q]
        self._tips = np.array(tips)[:, :2]

    def posture(self, p_xy) -> np.ndarray:
        """The nominal joint angles whose tip is nearest a tip position (progress, not time).

        Indexing the posture by where the tip is rather than by the clock keeps the elbow's
        planned swings (round a post) where the plan put them when the re-plans run the push
        faster or slower than the nominal.
        """
        k = int(np.argmin(np.sum((self._tips - np.asarray(p_xy)[:2]) ** 2, axis=1)))
        return self.nominal.q[k]

    def __call__(self, st: SimState) -> ArmCommand:
        """Re-plan when due (inside PushMPC), then the joint command of the tip command."""
        cmd = self.mpc(st)
        if self.mpc.reference is not self._seen:
            self._audit(st.t)
            self._seen = self.mpc.reference
        p = np.r_[cmd.position, self.model.tip_height]
        post = self.posture(cmd.position)
        dt = self.options.execution.control_period
        # a jump of the tip command (a late plan, a fallback) must not become a torque spike
        lim = SPEED_SHARE * self.model.v_max
        _, qdot = self.ik.step(self.q_ref, p, np.r_[cmd.velocity, 0.0], dt, post,
                               avoid=self.avoid, qdot_max=lim)  # fmt: skip
        qdot = self.avoid.guard(self.q_ref, dt * qdot) / dt  # clearance before the tip
        q_next = np.clip(self.q_ref + dt * qdot, self.model.q_lo, self.model.q_hi)
        q_cmd = self.q_ref
        self.q_ref = q_next
        return ArmCommand(q_cmd, qdot, np.zeros_like(qdot), st.contact_force)

    def _audit(self, t: float) -> bool:
        """Map the followed slider-level plan to joints (differential IK) and audit it.

        Returns:
            Whether its joint path keeps within the joint limits and clear of every object.
        """
        ref = self.mpc.reference
        ts = ref.t[ref.t + self.mpc.reference_t0 >= t - 1e-9]
        if ts.size < 2:
            return True
        q, qs = self.q_ref.copy(), []
        xy = ref.sample(ts, "pusher_xy")
        gain = self.avoid.gain
        for k in range(len(ts)):
            p = np.r_[xy[k], self.model.tip_height]
            post = self.posture(xy[k])
            h = (ts[k] - ts[k - 1]) / 3 if k else 0.0
            # as the controller over the interval: posture pulled at 1/s, obstacles pushed
            # away at ``gain``/s (at most to the end of their repulsion), tip by Newton steps
            share = min(1.0, h * gain) / gain

            def avoid(x, s=share):
                return s * self.avoid(x)

            for _ in range(3):
                q1, _ = self.ik.step(q, p, np.zeros(3), 1.0, post, gain=1.0, post=min(1.0, h),
                                     avoid=avoid)  # fmt: skip
                q1 = q + self.avoid.guard(q, q1 - q)
                q = np.clip(q1, self.model.q_lo, self.model.q_hi)  # as the controller does
            qs.append(q.copy())
        Q = np.array(qs)
        X = ref.sample(ts, "slider_pose")
        dist = distances(self.model, Q, X, self._pairs, cutoff=EXACT_BELOW)
        self.check.min_clearance_m.append(min(float(d.min()) for d in dist.values()))
        margin = np.minimum(Q - self.model.q_lo, self.model.q_hi - Q).min()
        self.check.min_limit_margin_rad.append(float(margin))
        return bool(self.check.min_clearance_m[-1] >= 0)

    def summary(self) -> dict:
        """The re-plan summary of the point pusher's controller and the arm audit."""
        out = self.mpc.summary()
        cpu = [r.cpu_time_s for r in self.mpc.records]
        out["replan_cpu_time_max_s"] = float(max(cpu, default=0.0))
        c = self.check
        out["replan_arm_min_clearance_m"] = min(c.min_clearance_m, default=None)
        out["replan_arm_min_limit_margin_rad"] = min(c.min_limit_margin_rad, default=None)
        out["replans_arm_checked"] = len(c.min_clearance_m)
        out["replans_arm_unsafe"] = int(sum(d < 0 for d in c.min_clearance_m)
                                        + sum(m < 0 for m in c.min_limit_margin_rad))  # fmt: skip
        return out
