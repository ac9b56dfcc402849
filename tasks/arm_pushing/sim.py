"""MuJoCo execution of an arm push: computed-torque control of the joints, the slider free."""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from tasks.arm_pushing.model import OBSTACLE_PREFIX, TIP_SITE, TOOL_GEOMS, ArmPushingModel
from tasks.pushing import (
    PUSHER_GEOM,
    PUSHER_PAIR,
    SLIDER_BODY,
    SLIDER_GEOM,
    SLIDER_JOINTS,
    SUPPORT_PREFIX,
    TABLE_GEOM,
    Mismatch,
    SimState,
)
from toolkit.errors import ModelError, SimulationError
from toolkit.sim.contacts import contact_force, contact_index, world_force

KP, KD = 2500.0, 100.0
"""Computed-torque gains [1/s^2], [1/s] (M-scaled PD: docs/model_and_physics.md#arm-in-mujoco)."""


@dataclass(frozen=True)
class ArmCommand:
    """Joint reference at a control tick, held first order until the next one.

    Attributes:
        q: joint angles [rad]; the reference moves on with v.
        v: joint velocities [rad/s].
        a: joint accelerations [rad/s^2] (feed-forward).
        force: expected force of the tip on the slider, world x, y [N] (feed-forward J^T f).
    """

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    force: np.ndarray


@dataclass
class ArmRollout:
    """A recorded run (one row per record period).

    Attributes:
        t: times [s]; slider_pose (K, 3) [m, m, rad] unwrapped; q, v (K, 7) joint states;
        q_ref (K, 7) references; tau (K, 7) applied torques [N m]; tip_xy (K, 2) [m];
        in_contact (K,) tip-slider contact; link_clearance (K,) smallest MuJoCo distance of
        an arm or tool geom to obstacles and table [m]; obstacle_distance (K,) slider to
        obstacles [m]; arm_collisions: steps with an arm contact other than tip-slider;
        max_torque_ratio: peak |tau| / limit over all steps; clipped_steps.
    """

    t: np.ndarray
    slider_pose: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    tip_xy: np.ndarray
    in_contact: np.ndarray
    link_clearance: np.ndarray
    obstacle_distance: np.ndarray
    arm_collisions: int = 0
    max_torque_ratio: float = 0.0
    clipped_steps: int = 0
    collision_pairs: dict = field(default_factory=dict)


class ActuatorInverse:
    """Controls that make actuators ``ids`` give a wanted force [N m]: ``ctrl = (f - bias) / gain``.

    MuJoCo's actuator force is ``gain * ctrl + bias`` with gain and bias affine in the
    actuator's length and velocity (a motor: gain 1, bias 0, so ctrl = force; a position
    servo: gain kp, bias -kp q - kv v). The model's numbers are read and checked once here;
    a call is arithmetic on the state (after ``mj_step1``: lengths and velocities).

    Raises:
        ModelError: an actuator whose gain or bias is not fixed/affine/none, or whose gain can
            vanish (a zero constant gain).
    """

    def __init__(self, m: mujoco.MjModel, ids: np.ndarray) -> None:
        ids = np.asarray(ids)
        gtype, btype = m.actuator_gaintype[ids], m.actuator_biastype[ids]
        if np.any(gtype > int(mujoco.mjtGain.mjGAIN_AFFINE)) or np.any(
            btype > int(mujoco.mjtBias.mjBIAS_AFFINE)
        ):
            raise ModelError("an arm actuator has a gain or bias other than fixed/affine")
        affine = gtype == int(mujoco.mjtGain.mjGAIN_AFFINE)
        self.ids = ids
        self.gain = m.actuator_gainprm[ids, :3] * np.c_[np.ones(len(ids)), affine, affine]
        self.bias = (
            m.actuator_biasprm[ids, :3] * (btype == int(mujoco.mjtBias.mjBIAS_AFFINE))[:, None]
        )
        if np.any(self.gain[:, 0] == 0) and not np.all(affine):
            raise ModelError("an arm actuator has zero gain")

    def __call__(self, d: mujoco.MjData, force) -> np.ndarray:
        """The controls for ``force`` (one per actuator) at ``d``'s state."""
        length, vel = d.actuator_length[self.ids], d.actuator_velocity[self.ids]
        gain = self.gain[:, 0] + self.gain[:, 1] * length + self.gain[:, 2] * vel
        bias = self.bias[:, 0] + self.bias[:, 1] * length + self.bias[:, 2] * vel
        return (np.asarray(force, float) - bias) / gain


def _ids(m, kind, names) -> np.ndarray:
    out = np.array([mujoco.mj_name2id(m, kind, n) for n in names])
    if np.any(out < 0):
        raise SimulationError(f"scene lacks one of {list(names)}")
    return out


class ArmSim:
    """The world of an :class:`ArmPushingModel` stepped under computed-torque control."""

    def __init__(self, model: ArmPushingModel, contact_threshold: float = 0.02) -> None:
        self.am = model
        self.m = m = model.model
        self.d = mujoco.MjData(m)
        jnt = _ids(m, mujoco.mjtObj.mjOBJ_JOINT, model.joints)
        self.qa, self.va = m.jnt_qposadr[jnt], m.jnt_dofadr[jnt]
        self.act = _ids(m, mujoco.mjtObj.mjOBJ_ACTUATOR, [f"{n}_motor" for n in model.joints])
        self.ctrl_for = ActuatorInverse(m, self.act)
        sj = _ids(m, mujoco.mjtObj.mjOBJ_JOINT, SLIDER_JOINTS)
        self.qs, self.vs = m.jnt_qposadr[sj], m.jnt_dofadr[sj]
        self.site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
        self.tip, self.box = _ids(m, mujoco.mjtObj.mjOBJ_GEOM, [PUSHER_GEOM, SLIDER_GEOM])
        self.arm_geoms = _ids(m, mujoco.mjtObj.mjOBJ_GEOM, [*model.arm_geoms(), PUSHER_GEOM])
        names = [*model.obstacle_names(), TABLE_GEOM]
        self.objects = _ids(m, mujoco.mjtObj.mjOBJ_GEOM, names)
        self.obstacles = self.objects[:-1]
        self.arm_set = set(self.arm_geoms.tolist())
        self.threshold = contact_threshold
        self._M = np.zeros((m.nv, m.nv))
        self._J = np.zeros((3, m.nv))
        self._fromto = np.zeros(6)
        self.force = np.zeros(2)

    def reset(self, slider_pose, q0, settle_s: float = 0.05) -> None:
        """Place slider and arm, hold the arm while the slider settles, zero the clock."""
        m, d = self.m, self.d
        mujoco.mj_resetData(m, d)
        d.qpos[self.qs] = [slider_pose[0], slider_pose[1], 0.0, slider_pose[2]]
        d.qpos[self.qa] = q0
        zero = np.zeros(len(self.qa))
        hold = ArmCommand(np.asarray(q0, float), zero, zero, np.zeros(2))
        for _ in range(int(round(settle_s / m.opt.timestep))):
            self._step(hold, 0.0)
        d.qpos[self.qs[[0, 1]]] = slider_pose[:2]
        d.qpos[self.qs[3]] = slider_pose[2]
        d.qpos[self.qa] = q0
        d.qvel[:] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)

    def state(self) -> SimState:
        """What the point pusher's controllers see: slider, tip centre and contact."""
        d = self.d
        i = contact_index(d, self.tip, self.box)
        f = contact_force(self.m, d, i)
        fw = world_force(d, i, f, self.tip) if i >= 0 else np.zeros(3)
        mujoco.mj_jacSite(self.m, d, self._J, None, self.site)
        return SimState(
            t=float(d.time),
            slider_pose=d.qpos[self.qs[[0, 1, 3]]].copy(),
            slider_velocity=d.qvel[self.vs[[0, 1, 3]]].copy(),
            pusher_xy=d.site_xpos[self.site, :2].copy(),
            pusher_velocity=(self._J[:2] @ d.qvel).copy(),
            in_contact=bool(i >= 0 and f[0] > self.threshold),
            contact_force=fw[:2],
        )

    def arm_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles [rad] and velocities [rad/s]."""
        return self.d.qpos[self.qa].copy(), self.d.qvel[self.va].copy()

    def _step(self, cmd: ArmCommand, elapsed: float) -> np.ndarray:
        """One physics step under the held command; returns the applied torques [N m]."""
        m, d = self.m, self.d
        mujoco.mj_step1(m, d)
        qr = cmd.q + cmd.v * elapsed + 0.5 * cmd.a * elapsed**2
        vr = cmd.v + cmd.a * elapsed
        q, v = d.qpos[self.qa], d.qvel[self.va]
        mujoco.mj_fullM(m, d, self._M)
        M = self._M[np.ix_(self.va, self.va)]
        mujoco.mj_jacSite(m, d, self._J, None, self.site)
        J = self._J[:2, self.va]
        acc = cmd.a + KP * (qr - q) + KD * (vr - v)
        bias = d.qfrc_bias[self.va] - d.qfrc_passive[self.va]
        tau = M @ acc + bias + J.T @ np.asarray(cmd.force, float)
        lim = self.am.effort
        d.ctrl[self.act] = self.ctrl_for(d, np.clip(tau, -lim, lim))
        mujoco.mj_step2(m, d)
        if not np.all(np.isfinite(d.qpos)):
            raise SimulationError(f"MuJoCo diverged at t = {d.time:.3f} s")
        return tau

    def _arm_contacts(self) -> list[tuple[int, int]]:
        """Contacts of an arm or tool geom with anything but the tip-slider push."""
        d, out = self.d, []
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
            if (g1 in self.arm_set or g2 in self.arm_set) and {g1, g2} != {self.tip, self.box}:
                out.append((g1, g2))
        return out

    def link_clearance(self) -> float:
        """Smallest MuJoCo distance of an arm or tool geom to obstacles and the table [m]."""
        best = np.inf
        for g in self.arm_geoms:
            for o in self.objects:
                dist = mujoco.mj_geomDistance(self.m, self.d, int(g), int(o), 0.3, self._fromto)
                best = min(best, float(dist))
        return best

    def obstacle_distance(self) -> float:
        """Smallest slider-obstacle distance [m] (inf without obstacles)."""
        best = np.inf
        for o in self.obstacles:
            best = min(best, float(mujoco.mj_geomDistance(self.m, self.d, int(self.box), int(o),
                                                          0.3, self._fromto)))  # fmt: skip
        return best

    def rollout(
        self,
        controller: Callable[[SimState], ArmCommand],
        duration: float,
        control_period: float = 0.01,
        record_period: float = 0.01,
    ) -> ArmRollout:
        """Run a controller (called every control period with the state) for a duration [s]."""
        m, d = self.m, self.d
        k_ctrl = int(round(control_period / m.opt.timestep))
        k_rec = int(round(record_period / m.opt.timestep))
        n = int(round(duration / m.opt.timestep))
        rows, coll, pairs, peak, clipped = [], 0, {}, 0.0, 0
        cmd, t_cmd, tau = None, 0.0, np.zeros(len(self.qa))
        for k in range(n + 1):
            if k % k_ctrl == 0 and k < n:
                cmd, t_cmd = controller(self.state()), d.time
            if k % k_rec == 0 or k == n:
                rows.append(self._record(cmd, d.time - t_cmd, tau))
            if k == n:
                break
            tau = self._step(cmd, d.time - t_cmd)
            ratio = float(np.max(np.abs(tau) / self.am.effort))
            peak, clipped = max(peak, ratio), clipped + (ratio > 1.0)
            hits = self._arm_contacts()
            coll += bool(hits)
            for h in hits:
                key = "|".join(sorted(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or str(g)
                                      for g in h))  # fmt: skip
                pairs[key] = pairs.get(key, 0) + 1
        cols = list(zip(*rows, strict=True))
        pose = np.array(cols[1])
        pose[:, 2] = np.unwrap(pose[:, 2])
        return ArmRollout(
            np.array(cols[0]), pose, np.array(cols[2]), np.array(cols[3]), np.array(cols[4]),
            np.array(cols[5]), np.array(cols[6]), np.array(cols[7], bool), np.array(cols[8]),
            np.array(cols[9]), coll, peak, clipped, pairs,
        )  # fmt: skip

    def _record(self, cmd: ArmCommand, elapsed: float, tau) -> tuple:
        d = self.d
        q, v = self.arm_state()
        qr = cmd.q + cmd.v * elapsed if cmd is not None else q
        st = self.state()
        return (float(d.time), st.slider_pose, q, v, qr, np.array(tau), st.pusher_xy,
                st.in_contact, self.link_clearance(), self.obstacle_distance())  # fmt: skip


def obstacle_geom_names(model: ArmPushingModel) -> list[str]:
    """MuJoCo names of the obstacle geoms."""
    return [f"{OBSTACLE_PREFIX}{i}" for i in range(len(model.obstacles))]


def tool_geom_names() -> tuple[str, ...]:
    """MuJoCo names of the tool's geoms."""
    return TOOL_GEOMS


def mismatched(model: ArmPushingModel, world: Mismatch) -> ArmPushingModel:
    """A copy whose MuJoCo slider has other friction and mass than the planner assumes.

    As the point pusher's scene under a :class:`tasks.pushing.Mismatch`: the slider-table
    friction (support geoms and table, MuJoCo mixes them by the maximum) and the tip-slider
    pair's are scaled by ``world.friction_scale``, the mass and inertia of every body of the
    slider's subtree by ``world.mass_scale``. Only ``model.model`` differs (the planner's
    numbers stay). Scales of 1 return ``model`` itself.

    Raises:
        ModelError: The scene lacks the slider, its supports, the table or the pair.
    """
    if not world.differs:
        return model
    friction_scale, mass_scale = world.friction_scale, world.mass_scale
    m = copy.copy(model.model)
    root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, SLIDER_BODY)
    sub = [b for b in range(m.nbody) if _in_subtree(m, b, root)]
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(m.ngeom)]
    sup = [g for g in range(m.ngeom)
           if int(m.geom_bodyid[g]) in sub and names[g].startswith(SUPPORT_PREFIX)]  # fmt: skip
    table = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, TABLE_GEOM)
    pair = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, PUSHER_PAIR)
    if root < 0 or table < 0 or pair < 0 or not sup:
        raise ModelError("arm-pushing scene lacks the slider, its supports, the table or the pair")
    m.geom_friction[[*sup, table], 0] *= friction_scale
    m.pair_friction[pair, :2] *= friction_scale
    m.body_mass[sub] *= mass_scale
    m.body_inertia[sub] *= mass_scale
    mujoco.mj_setConst(m, mujoco.MjData(m))  # subtree masses
    return replace(model, model=m)


def _in_subtree(m: mujoco.MjModel, b: int, root: int) -> bool:
    while b > 0:
        if b == root:
            return True
        b = int(m.body_parentid[b])
    return False
