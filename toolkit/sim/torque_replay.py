"""MuJoCo replay of a joint-torque plan: feed-forward torques plus PD on the planned states."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from toolkit.errors import SimulationError


@dataclass
class TorqueRollout:
    """What happened in MuJoCo when a torque plan was replayed.

    Attributes:
        t: (K,) simulation times [s] (every physics step, from 0).
        qpos: (K, nq) joint positions [rad].
        qvel: (K, nv) joint velocities [rad/s].
        q_ref: (K, nv) planned joint positions at those times [rad].
        tau: (K, nv) joint torques applied [N m] (feed-forward + PD, after clipping).
        tau_ff: (K, nv) planned feed-forward part [N m].
        pair_distance: "geom1|geom2" -> (K,) MuJoCo signed distance [m] of each watched pair.
        contacts: number of steps with a MuJoCo contact between a watched pair.
        clipped_steps: number of steps where a torque hit its actuator limit.
    """

    t: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    tau_ff: np.ndarray
    pair_distance: dict[str, np.ndarray] = field(default_factory=dict)
    contacts: int = 0
    clipped_steps: int = 0

    @property
    def min_distance(self) -> float:
        """Smallest MuJoCo distance over the watched pairs and the rollout [m]."""
        return min((float(d.min()) for d in self.pair_distance.values()), default=float("inf"))

    @property
    def max_penetration(self) -> float:
        """Deepest penetration of a watched pair [m] (0 when they never overlap)."""
        return max(0.0, -self.min_distance)


def _actuator_map(m: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Dof index and gear of each actuator; refuses actuators that are not joint motors."""
    dofs, gears = np.zeros(m.nu, dtype=int), np.zeros(m.nu)
    for a in range(m.nu):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"actuator {a}"
        if int(m.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            raise SimulationError(f"{name}: torque replay needs joint actuators")
        if int(m.actuator_biastype[a]) != int(mujoco.mjtBias.mjBIAS_NONE) or m.actuator_dyntype[a]:
            raise SimulationError(f"{name}: torque replay needs plain motors (no bias/dynamics)")
        j = int(m.actuator_trnid[a, 0])
        if int(m.jnt_type[j]) not in (
            int(mujoco.mjtJoint.mjJNT_HINGE),
            int(mujoco.mjtJoint.mjJNT_SLIDE),
        ):
            raise SimulationError(f"{name}: only hinge and slide joints are supported")
        dofs[a], gears[a] = m.jnt_dofadr[j], m.actuator_gear[a, 0] * m.actuator_gainprm[a, 0]
    if len(set(dofs.tolist())) != m.nu or m.nu != m.nv:
        raise SimulationError(f"need one motor per dof (nu = {m.nu}, nv = {m.nv})")
    return dofs, gears


def _geom_ids(m: mujoco.MjModel, pairs: Sequence[tuple[str, str]]) -> list[tuple[int, int]]:
    ids = []
    for g1, g2 in pairs:
        i1 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g1)
        i2 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g2)
        if i1 < 0 or i2 < 0:
            raise SimulationError(f"unknown geom in watched pair ({g1!r}, {g2!r})")
        ids.append((i1, i2))
    return ids


def _plan_arrays(m: mujoco.MjModel, times, q, v, tau) -> tuple[np.ndarray, ...]:
    """The plan as float arrays (t, Q, V, U), checked against each other and the model."""
    t = np.asarray(times, dtype=float).ravel()
    Q, V, U = (np.asarray(a, dtype=float) for a in (q, v, tau))
    K = t.size - 1
    if K < 1 or np.any(np.diff(t) <= 0):
        raise SimulationError("times must be increasing with at least 2 nodes")
    if Q.shape != (K + 1, m.nv) or V.shape != (K + 1, m.nv) or U.shape != (K, m.nv):
        raise SimulationError(
            f"shapes q {Q.shape}, v {V.shape}, tau {U.shape} do not fit {K + 1} nodes, nv {m.nv}"
        )
    if m.nq != m.nv:
        raise SimulationError("torque replay supports hinge/slide joints only (nq == nv)")
    if int(m.opt.integrator) == int(mujoco.mjtIntegrator.mjINT_RK4):
        raise SimulationError("torque replay steps with mj_step1/mj_step2, which RK4 cannot do")
    return t, Q, V, U


class _Watch:
    """MuJoCo distances and contacts of watched geom pairs, recorded step by step."""

    def __init__(self, m: mujoco.MjModel, pairs: Sequence[tuple[str, str]], steps: int,
                 distmax: float):  # fmt: skip
        self.m, self.distmax = m, distmax
        self.ids = _geom_ids(m, pairs)
        self.dist = {f"{a}|{b}": np.zeros(steps) for a, b in pairs}
        self.sorted = np.sort(np.array(self.ids, dtype=int).reshape(-1, 2), axis=1)
        self.contacts = 0
        self._fromto = np.zeros(6)

    def record(self, d: mujoco.MjData, s: int) -> None:
        """Distances of every pair at step s, and whether one of them is in contact."""
        for (i1, i2), rec in zip(self.ids, self.dist.values(), strict=True):
            rec[s] = mujoco.mj_geomDistance(self.m, d, i1, i2, self.distmax, self._fromto)
        if d.ncon and len(self.sorted):
            g = np.sort(np.column_stack([d.contact.geom1, d.contact.geom2]), axis=1)
            self.contacts += bool((g[:, None, :] == self.sorted[None]).all(-1).any())


class _Controller:
    """Feed-forward torque of the current interval plus M(q)-scaled PD on the references."""

    def __init__(self, m: mujoco.MjModel, kp, kd):
        self.m = m
        self.dofs, self.gears = _actuator_map(m)
        self.kp = np.broadcast_to(kp, (m.nv,)).astype(float)
        self.kd = np.broadcast_to(kd, (m.nv,)).astype(float)
        self.lo = np.where(m.actuator_ctrllimited, m.actuator_ctrlrange[:, 0], -np.inf)
        self.hi = np.where(m.actuator_ctrllimited, m.actuator_ctrlrange[:, 1], np.inf)
        self._M = np.zeros((m.nv, m.nv))
        self.clipped = 0

    def apply(self, d: mujoco.MjData, ff: np.ndarray, qr: np.ndarray, vr: np.ndarray):
        """Set ``d.ctrl`` (clipped to the control range); returns the applied joint torques."""
        mujoco.mj_fullM(self.m, d, self._M)
        cmd = ff + self._M @ (self.kp * (qr - d.qpos) + self.kd * (vr - d.qvel))
        ctrl = cmd[self.dofs] / self.gears
        self.clipped += bool(np.any((ctrl < self.lo) | (ctrl > self.hi)))
        d.ctrl[:] = np.clip(ctrl, self.lo, self.hi)
        applied = np.zeros(self.m.nv)
        applied[self.dofs] = d.ctrl * self.gears
        return applied


def replay_torques(
    model: mujoco.MjModel,
    times: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    *,
    kp: float | Sequence[float] = 400.0,
    kd: float | Sequence[float] = 40.0,
    settle: float = 0.0,
    watch: Sequence[tuple[str, str]] = (),
    distmax: float = 0.5,
) -> TorqueRollout:
    """Replay a plan of joint torques in MuJoCo with PD correction on the planned states.

    The plan has states at its nodes ``times`` (K+1) and one torque per interval (K, held over
    the interval, the toolkit's convention for controls). At each physics step the applied
    torque is ``tau_k + M(q) (kp (q_ref − q) + kd (v_ref − v))``, with q_ref, v_ref interpolated
    linearly between nodes and M(q) MuJoCo's joint-space mass matrix, clipped to the actuators'
    control range. Scaling the PD by M(q) gives every joint the same error dynamics
    (ω = √kp, ζ = kd / (2√kp)); fixed torque gains either do nothing on a heavy proximal
    joint or make a light distal joint unstable with MuJoCo's explicit control at 2 ms.
    After the plan, the last node is held for ``settle`` seconds with no feed-forward.
    Each step runs ``mj_step1`` first, so M(q), the watched distances and the contacts are
    those of the current state (not of the previous one, as straight after ``mj_step``), then
    sets the controls and integrates with ``mj_step2`` (Euler and implicit integrators).

    Args:
        model: MuJoCo model (one motor per dof); q, v as its qpos, qvel.
        times: (K+1,) node times [s].
        q: (K+1, nv) planned joint positions [rad].
        v: (K+1, nv) planned joint velocities [rad/s].
        tau: (K, nv) planned joint torques [N m].
        kp: PD stiffness [1/s²] (scalar or per joint), scaled by M(q).
        kd: PD damping [1/s], scaled by M(q).
        settle: hold time after the plan [s].
        watch: geom name pairs whose distance (``mj_geomDistance``) and contacts are recorded.
        distmax: distances beyond this are reported as this value [m].

    Raises:
        SimulationError: wrong shapes, unsupported actuators or integrator (RK4), unknown
            geoms, or divergence.
    """
    m = model
    t, Q, V, U = _plan_arrays(m, times, q, v, tau)
    K = t.size - 1
    ctl = _Controller(m, kp, kd)
    dt, T = m.opt.timestep, t[-1] - t[0]
    steps = int(round((T + settle) / dt)) + 1
    watched = _Watch(m, watch, steps, distmax)
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = Q[0], V[0]
    rec = {k: np.zeros((steps, m.nv)) for k in ("qpos", "qvel", "q_ref", "tau", "tau_ff")}
    # references on the step times, once (np.interp per joint per step dominated the loop)
    tps = np.minimum(np.arange(steps) * dt, T) + t[0]
    Q_ref = np.column_stack([np.interp(tps, t, Q[:, j]) for j in range(m.nv)])
    V_ref = np.column_stack([np.interp(tps, t, V[:, j]) for j in range(m.nv)])
    zero = np.zeros(m.nv)
    for s in range(steps):
        mujoco.mj_step1(m, d)  # kinematics, M(q) and contacts of the current state
        ts = s * dt
        k = min(int(np.searchsorted(t, tps[s], side="right")) - 1, K - 1)
        ff, vr = (U[k], V_ref[s]) if ts < T else (zero, zero)
        applied = ctl.apply(d, ff, Q_ref[s], vr)
        watched.record(d, s)
        for name, val in (("qpos", d.qpos), ("qvel", d.qvel), ("q_ref", Q_ref[s]),
                          ("tau", applied), ("tau_ff", ff)):  # fmt: skip
            rec[name][s] = val
        mujoco.mj_step2(m, d)
        if not np.all(np.isfinite(d.qpos)):
            raise SimulationError(f"MuJoCo diverged at t = {ts:.3f} s")
    return TorqueRollout(
        np.arange(steps) * dt, rec["qpos"], rec["qvel"], rec["q_ref"], rec["tau"], rec["tau_ff"],
        watched.dist, watched.contacts, ctl.clipped,
    )  # fmt: skip
