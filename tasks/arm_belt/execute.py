"""Both arms run a joint plan in MuJoCo under computed-torque control, the belt in their grip."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from tasks.arm_belt.model import Arm, ArmBeltModel
from tasks.arm_belt.problem import torques
from tasks.arm_belt.reference import Reference
from tasks.arm_belt.scene import ARMS, GRASP_SITE
from toolkit.errors import SimulationError

#: Computed-torque gains: tau = tau_ff + M(q) (KP e + KD de), the same error dynamics for
#: every joint (omega = 20 rad/s, critically damped), as toolkit.sim.torque_replay.
KP, KD = 400.0, 40.0
#: Hold after the release [s], then the retract's duration [s].
HOLD_S, RETRACT_S = 0.2, 1.0
#: The retract lifts each grasp site by this [m] and moves it out to its own side by this [m].
RETRACT_UP, RETRACT_OUT = 0.15, 0.05


@dataclass
class ArmPath:
    """One arm's schedule: the plan's nodes, then hold, then the retract to ``q_up``."""

    times: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    q_up: np.ndarray

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Reference q, v [rad, rad/s] at t [s] and the planned torque (None off the plan)."""
        T = self.times[-1]
        if t < T:
            k = min(int(np.searchsorted(self.times, t, side="right")) - 1, len(self.tau) - 1)
            s = (t - self.times[k]) / (self.times[k + 1] - self.times[k])
            return (self.q[k] + s * (self.q[k + 1] - self.q[k]),
                    self.v[k] + s * (self.v[k + 1] - self.v[k]), self.tau[k])  # fmt: skip
        s = np.clip((t - T - HOLD_S) / RETRACT_S, 0.0, 1.0)
        blend, rate = 0.5 * (1 - np.cos(np.pi * s)), 0.5 * np.pi * np.sin(np.pi * s) / RETRACT_S
        dq = self.q_up - self.q[-1]
        return self.q[-1] + blend * dq, rate * dq, None


@dataclass
class Watch:
    """What the controller saw at every physics step."""

    arm_collisions: int = 0
    belt_arm_contacts: int = 0
    max_joint_limit_violation_rad: float = 0.0
    max_torque_ratio: float = 0.0
    max_grasp_tracking_error_m: float = 0.0
    max_grasp_vertex_gap_m: float = 0.0
    collision_pairs: dict = field(default_factory=dict)
    clearance_t: list = field(default_factory=list)
    steps: int = 0


class Controller:
    """mjcb_control callback: computed torque on both arms, and the per-step checks."""

    def __init__(self, mj, model: ArmBeltModel, paths: list[ArmPath], ref: Reference, eqs):
        self.mj, self.paths, self.ref, self.eqs = mj, paths, ref, eqs
        self.watch = Watch()
        self.arms = []
        for arm in model.arms:
            jid = [mj.joint(f"{arm.name}_{n}").id for n in arm.joints]
            self.arms.append({
                "dof": mj.jnt_dofadr[jid], "qpos": mj.jnt_qposadr[jid], "effort": arm.effort,
                "act": [mj.actuator(f"{arm.name}_{n}_motor").id for n in arm.joints],
                "lo": mj.jnt_range[jid, 0], "hi": mj.jnt_range[jid, 1],
                "site": mj.site(f"{arm.name}_{GRASP_SITE}").id,
            })  # fmt: skip
        self.vertex = [mj.flex_vertadr[0] + v for v in ref.grasp_vertices]
        owner = {}
        for g in range(mj.ngeom):
            name = mj.body(mj.geom_bodyid[g]).name
            owner[g] = next((a for a in ARMS if name.startswith(f"{a}_")), None)
            if owner[g] is None and (mj.geom(g).name in ("table", "carriage")
                                     or mj.geom(g).name.startswith("pulley")):  # fmt: skip
                owner[g] = "env"
        self.owner = owner
        self._tmp = np.zeros(mj.nv)

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """Set both arms' torques for the current state and record the step's checks."""
        t = d.time
        for a, path in zip(self.arms, self.paths, strict=True):
            qr, vr, ff = path.at(t)
            q, v = d.qpos[a["qpos"]], d.qvel[a["dof"]]
            self._tmp[:] = 0.0
            self._tmp[a["dof"]] = KP * (qr - q) + KD * (vr - v)
            out = np.zeros(m.nv)
            mujoco.mj_mulM(m, d, out, self._tmp)
            base = ff if ff is not None else d.qfrc_bias[a["dof"]]
            tau = base + out[a["dof"]]
            self.watch.max_torque_ratio = max(self.watch.max_torque_ratio,
                                              float(np.max(np.abs(tau) / a["effort"])))  # fmt: skip
            d.ctrl[a["act"]] = tau
            over = np.maximum(a["lo"] - q, q - a["hi"]).max()
            w = self.watch
            w.max_joint_limit_violation_rad = max(w.max_joint_limit_violation_rad, float(over))
        self._checks(d)

    def _checks(self, d: mujoco.MjData) -> None:
        w, t = self.watch, d.time
        w.steps += 1
        if t <= self.ref.times[-1] and d.eq_active[self.eqs[0]]:
            target = self.ref.at(t)
            for h, a in enumerate(self.arms):
                site = d.site_xpos[a["site"]]
                err = float(np.linalg.norm(site - target[h]))
                gap = float(np.linalg.norm(d.flexvert_xpos[self.vertex[h]] - site))
                w.max_grasp_tracking_error_m = max(w.max_grasp_tracking_error_m, err)
                w.max_grasp_vertex_gap_m = max(w.max_grasp_vertex_gap_m, gap)
        hit = belt = False
        for i in range(d.ncon):
            g1, g2 = d.contact.geom[i]
            o1, o2 = self.owner.get(g1), self.owner.get(g2)
            if (o1 in ARMS or o2 in ARMS) and -1 in (g1, g2):
                belt = True
            elif o1 in ARMS and o2 is not None and o2 != o1 or o2 in ARMS and o1 not in (None, o2):
                hit = True
                key = f"{self.mj.geom(g1).name}|{self.mj.geom(g2).name}"
                w.collision_pairs[key] = w.collision_pairs.get(key, 0) + 1
        w.arm_collisions += hit
        w.belt_arm_contacts += belt


def arm_paths(model: ArmBeltModel, ref: Reference, Qs, Vs, As) -> list[ArmPath]:
    """Each arm's schedule from the plan: planned torques per interval and the retract pose."""
    from tasks.arm_belt.ik import GraspIK

    out = []
    for i, arm in enumerate(model.arms):
        Q, V, A = Qs[i], Vs[i], As[i]
        tau = np.array([np.asarray(torques(model, i, Q[k + 1], V[k + 1], A[k],
                                           ref.pull[k + 1, arm.hand])).ravel()
                        for k in range(len(A))])  # fmt: skip
        out.append(ArmPath(ref.times, Q, V, tau, _retract(arm, ref, Q[-1], GraspIK(arm, ref.ew))))
    return out


def _retract(arm: Arm, ref: Reference, q_end: np.ndarray, ik) -> np.ndarray:
    p = np.asarray(arm.grasp(q_end)[0]).ravel()
    side = 1.0 if arm.hand == 0 else -1.0
    target = p + np.r_[side * RETRACT_OUT * ref.ew, RETRACT_UP]
    q = ik.solve(target, q_end)
    if q is None:
        raise SimulationError(f"the {arm.name} arm has no retract pose above {np.round(p, 3)}")
    return q
