"""Controllers of the arm push: the joint plan open loop, and re-planning from MuJoCo's state."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tasks.arm_pushing.clearance import all_pairs, distances
from tasks.arm_pushing.ik import ToolIK
from tasks.arm_pushing.model import ArmPushingModel
from tasks.arm_pushing.path import joint_path
from tasks.arm_pushing.problem import push_task
from tasks.arm_pushing.scenarios import Scenario
from tasks.arm_pushing.sim import ArmCommand
from tasks.pushing.closed_loop import ClosedLoopOptions, PushMPC
from tasks.pushing.sim import SimState
from toolkit.plan import Plan

SPEED_SHARE = 0.25
"""Share of the joint speed limits the closed loop's joint references may use [-]."""


class OpenLoop:
    """The joint plan as references: q, v at the nodes (linear), a and f per interval."""

    def __init__(self, plan: Plan, sc: Scenario, model: ArmPushingModel) -> None:
        path = joint_path(plan, sc, model)
        self.t, self.q, self.v, self.a, self.f = path.t, path.q, path.v, path.a, path.f

    def reference(self, t: float) -> ArmCommand:
        """The planned joint reference at time t [s] (the last node held after the end)."""
        if t >= self.t[-1]:
            return ArmCommand(self.q[-1], np.zeros(7), np.zeros(7), np.zeros(2))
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


class ArmMPC:
    """Split re-planning: slider-level re-plans at 10 Hz, the arm through its kinematics.

    The slider-level push is re-planned by the point pusher's receding-horizon controller
    (:class:`tasks.pushing.PushMPC`: warm starts, time budget, fallback) from MuJoCo's slider
    pose and tip position; the arm tracks the tip path through differential IK (tool
    vertical, null space pulled towards the nominal joint plan) under computed torque, with
    the measured contact force as feed-forward. Each new slider-level plan is mapped to
    joint space along its nodes and audited (joint limits, Coal clearances of every arm
    geom); the results are in :attr:`check`.
    """

    def __init__(self, sc: Scenario, model: ArmPushingModel, nominal: Plan,
                 options: ClosedLoopOptions | None = None) -> None:  # fmt: skip
        self.sc, self.model = sc, model
        self.opt = options or ClosedLoopOptions()
        self.push = push_task(sc)
        self.mpc = PushMPC(self.push, model.params, nominal, self.opt)
        self.nominal = OpenLoop(nominal, sc, model)
        self.ik = ToolIK(model)
        self.q_ref = self.nominal.q[0].copy()
        self.check = ArmCheck()
        self._seen = None
        self._pairs = all_pairs(model)

    def __call__(self, st: SimState) -> ArmCommand:
        """Re-plan when due (inside PushMPC), then the joint command of the tip command."""
        cmd = self.mpc(st)
        if self.mpc.reference is not self._seen:
            self._seen = self.mpc.reference
            self._audit(st.t)
        p = np.r_[cmd.position, self.model.tip_height]
        post = self.nominal.reference(st.t).q
        dt = self.opt.control_period
        _, qdot = self.ik.step(self.q_ref, p, np.r_[cmd.velocity, 0.0], dt, post)
        # a jump of the tip command (a late plan, a fallback) must not become a torque spike
        qdot *= min(1.0, float(np.min(SPEED_SHARE * self.model.v_max / (np.abs(qdot) + 1e-12))))
        q_next = np.clip(self.q_ref + dt * qdot, self.model.q_lo, self.model.q_hi)
        q_cmd = self.q_ref
        self.q_ref = q_next
        return ArmCommand(q_cmd, qdot, np.zeros(7), st.contact_force)

    def _audit(self, t: float) -> None:
        """Map the followed slider-level plan to joints (differential IK) and audit it."""
        ref = self.mpc.reference
        ts = ref.t[ref.t + self.mpc.ref_t0 >= t - 1e-9]
        if ts.size < 2:
            return
        q, qs = self.q_ref.copy(), []
        xy = ref.sample(ts, "pusher_xy")
        for k in range(len(ts)):
            p = np.r_[xy[k], self.model.tip_height]
            post = self.nominal.reference(ts[k] + self.mpc.ref_t0).q
            for _ in range(3):  # Newton steps of the damped least squares, posture pulled
                q, _ = self.ik.step(q, p, np.zeros(3), 1.0, post, gain=1.0, post=0.3)
            qs.append(q.copy())
        Q = np.array(qs)
        X = ref.sample(ts, "slider_pose")
        dist = distances(self.model, Q, X, self._pairs)
        self.check.min_clearance_m.append(min(float(d.min()) for d in dist.values()))
        margin = np.minimum(Q - self.model.q_lo, self.model.q_hi - Q).min()
        self.check.min_limit_margin_rad.append(float(margin))

    def summary(self) -> dict:
        """The re-plan summary of the point pusher's controller and the arm audit."""
        out = self.mpc.summary()
        c = self.check
        out["replan_arm_min_clearance_m"] = min(c.min_clearance_m, default=None)
        out["replan_arm_min_limit_margin_rad"] = min(c.min_limit_margin_rad, default=None)
        out["replans_arm_checked"] = len(c.min_clearance_m)
        out["replans_arm_unsafe"] = int(sum(d < 0 for d in c.min_clearance_m)
                                        + sum(m < 0 for m in c.min_limit_margin_rad))  # fmt: skip
        return out
