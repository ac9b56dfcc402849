"""MuJoCo pusher-slider driven through the pusher's PD actuators by a controller callback."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from tasks.pushing.model import (
    PUSHER_ACTUATORS,
    PUSHER_BODY,
    PUSHER_GEOM,
    PUSHER_JOINTS,
    PUSHER_PAIR,
    SLIDER_BODY,
    SLIDER_GEOM,
    SLIDER_JOINTS,
    PushingScene,
    read_slider_params,
)
from toolkit.errors import ModelError, SimulationError
from toolkit.sim import rollout as sim_rollout
from toolkit.sim.contacts import contact_force, contact_index, min_distance, world_force
from toolkit.sim.scene import compile_spec

FRICTIONLESS = 1e-5
"""Friction put on the vertical tangent of the pusher contact (MuJoCo's smallest is 1e-5)."""


@dataclass(frozen=True)
class SimState:
    """What a controller sees of the simulation at a control tick.

    Attributes:
        t: Time since the start of the rollout [s].
        slider_pose: Slider (x, y, theta) in the world [m, m, rad].
        slider_velocity: Slider (vx, vy, omega) in the world [m/s, m/s, rad/s].
        pusher_xy: Pusher centre in the world [m].
        pusher_velocity: Pusher centre velocity in the world [m/s].
        in_contact: Whether the pusher touches the slider.
        contact_force: Horizontal force of the pusher on the slider in the world [N].
    """

    t: float
    slider_pose: np.ndarray
    slider_velocity: np.ndarray
    pusher_xy: np.ndarray
    pusher_velocity: np.ndarray
    in_contact: bool
    contact_force: np.ndarray


@dataclass(frozen=True)
class PusherCommand:
    """A pusher command, held first-order until the next control tick.

    Attributes:
        position: Target pusher centre in the world at the tick [m].
        velocity: Target pusher velocity in the world [m/s]; the target position moves with it.
        ready_t: Simulated time [s] from which the information behind the command (e.g. the
            plan it follows) was available; a command whose ready_t is after its tick is a
            late command (:attr:`Rollout.late_commands`).
    """

    position: np.ndarray
    velocity: np.ndarray
    ready_t: float = -np.inf


Controller = Callable[[SimState], PusherCommand]
"""A controller maps the simulated state at a control tick to a pusher command."""


@dataclass
class Rollout:
    """A recorded MuJoCo rollout (one row per recorded step).

    Attributes:
        t: Times [s], shape (K,).
        slider_pose: Slider (x, y, theta), shape (K, 3) [m, m, rad]; theta is unwrapped.
        pusher_xy: Pusher centre, shape (K, 2) [m].
        pusher_target: Commanded pusher centre, shape (K, 2) [m].
        in_contact: Pusher-slider contact with a normal force above the threshold, (K,).
        normal_force: Pusher-slider normal force, shape (K,) [N].
        obstacle_distance: Smallest signed distance slider-obstacles (negative inside),
            shape (K,) [m]; +inf without obstacles.
        vertical_friction_ratio: |vertical friction| / normal force at the pusher, (K,).
        commands: Controller calls (one per control tick).
        late_commands: Commands whose ``ready_t`` was after their tick.
    """

    t: np.ndarray
    slider_pose: np.ndarray
    pusher_xy: np.ndarray
    pusher_target: np.ndarray
    in_contact: np.ndarray
    normal_force: np.ndarray
    obstacle_distance: np.ndarray
    vertical_friction_ratio: np.ndarray
    commands: int = 0
    late_commands: int = 0


@dataclass(frozen=True)
class Mismatch:
    """How MuJoCo's slider differs from the planner's: a property of the simulated world.

    It changes the physics that the plan is run in (the open-loop replay, the closed loop's
    rollout), never what the planner or the controller assume.

    Attributes:
        friction_scale: MuJoCo's slider-table and pusher-slider friction over the planner's.
        mass_scale: MuJoCo's slider mass (and inertia) over the planner's.
    """

    friction_scale: float = 1.0
    mass_scale: float = 1.0

    def __post_init__(self) -> None:
        for name in ("friction_scale", "mass_scale"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and np.isfinite(v) and v > 0):
                raise ModelError(f"{name} must be a finite number > 0, got {v}")

    @property
    def differs(self) -> bool:
        """Whether either scale differs from 1."""
        return self.friction_scale != 1.0 or self.mass_scale != 1.0

    def report(self) -> dict:
        """``friction_scale`` and ``mass_scale`` (JSON-ready)."""
        return {"friction_scale": float(self.friction_scale), "mass_scale": float(self.mass_scale)}


def mismatched_scene(scene: PushingScene, world: Mismatch) -> PushingScene:
    """A copy of the scene whose slider has other friction and mass than the planner assumes.

    Both the slider-table friction and the pusher-slider pair friction are scaled by
    ``world.friction_scale``; the mass of every geom of the slider's subtree (box and support
    legs) by ``world.mass_scale`` (MuJoCo then scales the inertia with it). Scales of 1 return
    ``scene`` itself. The copy is rebuilt from ``scene.path`` and its obstacles (other
    :class:`PushingScene` edits, e.g. a support grid, are not carried over).
    """
    if not world.differs:
        return scene
    p, friction_scale, mass_scale = scene.params, world.friction_scale, world.mass_scale
    out = PushingScene(scene.path, scene.obstacles, mu_pusher=p.mu_pusher * friction_scale,
                       mu_ground=p.mu_ground * friction_scale)  # fmt: skip
    if mass_scale != 1.0:
        for g in out.spec.body(SLIDER_BODY).find_all("geom"):
            g.mass = float(g.mass) * mass_scale
        out.model = compile_spec(out.spec, "pusher-slider scene (mass scaled)")
        out.params = read_slider_params(out.model)
    return out


def _ids(m: mujoco.MjModel, kind, names) -> list[int]:
    return [mujoco.mj_name2id(m, kind, n) for n in names]


class PushingSim:
    """A MuJoCo pusher-slider that a controller drives through the pusher's PD actuators.

    Args:
        scene: The pushing scene (model and obstacles).
        frictionless_vertical: Keep the vertical tangent of the pusher contact frictionless,
            so that it does not eat the horizontal friction budget
            (docs/model_and_physics.md#pushing-in-mujoco, cause 1).
        contact_threshold: Normal force above which the pusher counts as in contact [N].
    """

    def __init__(
        self,
        scene: PushingScene,
        frictionless_vertical: bool = True,
        contact_threshold: float = 0.02,
    ) -> None:
        self.scene = scene
        self.model = m = scene.model
        self.data = mujoco.MjData(m)
        self.frictionless_vertical = frictionless_vertical
        self.contact_threshold = contact_threshold
        jid = _ids(m, mujoco.mjtObj.mjOBJ_JOINT, SLIDER_JOINTS)
        pid = _ids(m, mujoco.mjtObj.mjOBJ_JOINT, PUSHER_JOINTS)
        aid = _ids(m, mujoco.mjtObj.mjOBJ_ACTUATOR, PUSHER_ACTUATORS)
        if min(jid + pid + aid) < 0:
            raise SimulationError("scene lacks the slider/pusher joints or pusher actuators")
        self._qs = np.array([m.jnt_qposadr[j] for j in jid])
        self._vs = np.array([m.jnt_dofadr[j] for j in jid])
        self._qp = np.array([m.jnt_qposadr[j] for j in pid])
        self._vp = np.array([m.jnt_dofadr[j] for j in pid])
        self._act = np.array(aid)
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, PUSHER_BODY)
        self._pusher_origin = np.array(m.body_pos[body, :2])
        self._tip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, PUSHER_GEOM)
        self._box = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, SLIDER_GEOM)
        self._pair = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, PUSHER_PAIR)
        # the scene's value, not the model's: rollouts rewrite pair_friction as they go
        self._mu = float(scene.params.mu_pusher)
        self._obstacles = scene.obstacle_geom_ids()
        self._last_normal: np.ndarray | None = None

    # ----------------------------------------------------------------- state access
    def reset(self, slider_pose: np.ndarray, pusher_xy: np.ndarray, settle_s: float = 0.05):
        """Place slider and pusher, let the slider settle on its support, and zero the clock.

        Args:
            slider_pose: Initial slider (x, y, theta) [m, m, rad].
            pusher_xy: Initial pusher centre in the world [m] (held there while settling).
            settle_s: Settling time [s].
        """
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        m.pair_friction[self._pair, :2] = self._mu
        d.qpos[self._qs] = [slider_pose[0], slider_pose[1], 0.0, slider_pose[2]]
        d.qpos[self._qp] = np.asarray(pusher_xy, dtype=float) - self._pusher_origin
        self._last_normal = None
        target = np.asarray(pusher_xy, dtype=float)
        for _ in range(sim_rollout.steps_per(settle_s, m.opt.timestep)):
            self._apply(target, np.zeros(2))
            mujoco.mj_step(m, d)
        d.qpos[self._qs[:2]] = slider_pose[:2]
        d.qpos[self._qs[3]] = slider_pose[2]
        d.qvel[:] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)

    def slider_pose(self) -> np.ndarray:
        """Return the slider (x, y, theta) [m, m, rad]."""
        return self.data.qpos[self._qs[[0, 1, 3]]].copy()

    def pusher_xy(self) -> np.ndarray:
        """Return the pusher centre in the world [m]."""
        return self.data.qpos[self._qp] + self._pusher_origin

    def _pusher_contact(self) -> tuple[int, np.ndarray]:
        """Index of the pusher-slider contact (-1 if none) and its force in the contact frame."""
        i = contact_index(self.data, self._tip, self._box)
        return i, contact_force(self.model, self.data, i)

    def state(self) -> SimState:
        """Return the current state as a controller sees it."""
        d = self.data
        i, f = self._pusher_contact()
        fw = world_force(d, i, f, self._tip) if i >= 0 else np.zeros(3)
        return SimState(
            t=float(d.time),
            slider_pose=self.slider_pose(),
            slider_velocity=d.qvel[self._vs[[0, 1, 3]]].copy(),
            pusher_xy=self.pusher_xy(),
            pusher_velocity=d.qvel[self._vp].copy(),
            in_contact=bool(i >= 0 and f[0] > self.contact_threshold),
            contact_force=fw[:2],
        )

    # ----------------------------------------------------------------- stepping
    def _apply(self, target: np.ndarray, velocity: np.ndarray) -> None:
        d = self.data
        d.ctrl[self._act[:2]] = target - self._pusher_origin
        d.ctrl[self._act[2:]] = velocity
        if self.frictionless_vertical:
            self._set_pair_friction()

    def _set_pair_friction(self) -> None:
        """Give the pusher pair friction mu on the horizontal tangent and ~0 on the vertical one.

        MuJoCo builds the frame of a contact from its normal alone: the first tangent is world y
        made orthogonal to the normal when |n_y| < 0.5, world z otherwise. For a horizontal
        normal that makes one tangent horizontal and the other vertical, in an order that flips
        at |n_y| = 0.5; the normal of the last step predicts the next frame.
        """
        i = contact_index(self.data, self._tip, self._box)  # every step: the index, no force
        if i >= 0:
            n = self.data.contact[i].frame[:3]
            self._last_normal = n.copy()
        else:
            n = self._predicted_normal()
        first_is_vertical = abs(n[1]) >= 0.5
        fr = self.model.pair_friction[self._pair]
        fr[0], fr[1] = (FRICTIONLESS, self._mu) if first_is_vertical else (self._mu, FRICTIONLESS)

    def _predicted_normal(self) -> np.ndarray:
        """Normal from the pusher centre to the closest point of the slider box (world)."""
        pose = self.slider_pose()
        c, s = np.cos(pose[2]), np.sin(pose[2])
        q = np.array([[c, s], [-s, c]]) @ (self.pusher_xy() - pose[:2])
        hx, hy = self.scene.params.half_x, self.scene.params.half_y
        p = np.clip(q, [-hx, -hy], [hx, hy])
        dn = p - q
        if np.linalg.norm(dn) < 1e-12:
            return np.array([1.0, 0.0, 0.0])
        dw = np.array([[c, -s], [s, c]]) @ (dn / np.linalg.norm(dn))
        return np.array([dw[0], dw[1], 0.0])

    def obstacle_distance(self) -> float:
        """Smallest signed distance between the slider box and any obstacle [m] (+inf if none)."""
        return min_distance(self.model, self.data, self._box, self._obstacles)

    def rollout(
        self,
        controller: Controller,
        duration: float,
        control_period: float = 0.01,
        record_period: float = 0.01,
    ) -> Rollout:
        """Run the controller in closed loop with MuJoCo for a given time.

        The controller is called at t = 0 and every `control_period`; its command is held
        first-order (target = position + velocity * elapsed) until the next call.

        Args:
            controller: Maps the simulated state to a pusher command.
            duration: Length of the rollout [s].
            control_period: Time between controller calls [s], a multiple of the time step.
            record_period: Time between recorded rows [s], a multiple of the time step.

        Returns:
            The recorded rollout.

        Raises:
            SimulationError: On bad periods, a non-finite command or a diverging simulation.
        """
        count = {"commands": 0, "late_commands": 0}

        def control() -> tuple[np.ndarray, np.ndarray]:
            cmd = controller(self.state())
            pos = np.asarray(cmd.position, dtype=float)
            vel = np.asarray(cmd.velocity, dtype=float)
            if pos.shape != (2,) or vel.shape != (2,) or not np.all(np.isfinite([pos, vel])):
                raise SimulationError(f"controller returned a bad command at t = {self.data.time}")
            count["commands"] += 1
            count["late_commands"] += int(getattr(cmd, "ready_t", -np.inf) > self.data.time + 1e-9)
            return pos, vel

        def apply(cmd, elapsed: float) -> None:
            self._apply(cmd[0] + cmd[1] * elapsed, cmd[1])

        def record(cmd, elapsed: float) -> tuple:
            return self._record(cmd[0] + cmd[1] * elapsed)

        rows = sim_rollout.run(self.model, self.data, duration, control, apply, record,
                               control_period, record_period)  # fmt: skip
        cols = list(zip(*rows, strict=True))
        pose = np.array(cols[1])
        pose[:, 2] = np.unwrap(pose[:, 2])
        return Rollout(
            t=np.array(cols[0]),
            slider_pose=pose,
            pusher_xy=np.array(cols[2]),
            pusher_target=np.array(cols[3]),
            in_contact=np.array(cols[4], dtype=bool),
            normal_force=np.array(cols[5]),
            obstacle_distance=np.array(cols[6]),
            vertical_friction_ratio=np.array(cols[7]),
            **count,
        )

    def _record(self, target: np.ndarray) -> tuple:
        i, f = self._pusher_contact()
        ratio = 0.0
        if i >= 0 and f[0] > self.contact_threshold:
            frame = self.data.contact[i].frame.reshape(3, 3)
            ratio = abs(float(frame[1:, 2] @ f[1:3])) / f[0]
        return (
            float(self.data.time),
            self.slider_pose(),
            self.pusher_xy(),
            np.array(target),
            bool(i >= 0 and f[0] > self.contact_threshold),
            float(f[0]) if i >= 0 else 0.0,
            self.obstacle_distance(),
            ratio,
        )
