"""The soft-wall cart-pole in MuJoCo: the shipped MJCF with other parameters, and data from it.

``models/cartpole/walls_lcs.xml`` is the source: :func:`compile_model` loads it through
``MjSpec`` and replaces masses, lengths, the wall distance and the stiffness (nothing is
written to disk; ``spec.to_xml()`` of :func:`scene_spec` gives the edited file if wanted). The
walls are matched to the planner's stiffness as in :func:`tasks.cartpole.model.set_wall_stiffness`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from tasks.cartpole.model import set_wall_stiffness
from tasks.cartpole.walls_data import KNOWN_MODEL, ExcitationDesign, WallCartPoleParams
from tasks.models import path as model_path
from toolkit.errors import SimulationError

SCENE = model_path("cartpole", KNOWN_MODEL)
#: MuJoCo needs a positive inertia: added to the pole's on every axis [kg m^2].
MIN_INERTIA = 1e-9


def scene_spec(params: WallCartPoleParams, timestep: float = 2e-4) -> mujoco.MjSpec:
    """The shipped MJCF with the masses, lengths and wall distance of ``params``.

    Args:
        params: Masses, lengths, wall distance (the stiffness is set on the compiled model).
        timestep: MuJoCo time step [s].
    """
    spec = mujoco.MjSpec.from_file(str(SCENE))
    spec.option.timestep = timestep
    spec.option.gravity = [0.0, 0.0, -params.g]
    spec.body("cart").mass = params.mc
    pole = spec.body("pole")
    pole.mass = params.mp
    pole.ipos = [0.0, 0.0, -params.lc]
    pole.inertia = [params.inertia + MIN_INERTIA, params.inertia + MIN_INERTIA, MIN_INERTIA]
    rod = spec.geom("pole")
    rod.pos, rod.size = [0.0, 0.0, -params.l / 2], [rod.size[0], params.l / 2, 0.0]
    spec.geom("tip").pos = [0.0, 0.0, -params.l]
    spec.site("tip").pos = [0.0, 0.0, -params.l]
    r_tip = spec.geom("tip").size[0]
    for name, sign in (("wall_right", 1.0), ("wall_left", -1.0)):
        wall = spec.geom(name)
        wall.pos = [sign * (params.d + r_tip), wall.pos[1], wall.pos[2]]
    return spec


def compile_model(params: WallCartPoleParams, timestep: float = 2e-4) -> mujoco.MjModel:
    """Compile the MJCF of ``params`` with the wall stiffness matched to ``params.k``."""
    model = scene_spec(params, timestep).compile()
    set_wall_stiffness(model, params.k)
    return model


def wall_force(model, data) -> float:
    """Total normal force [N] of the tip-wall contacts in ``data`` (after mj_forward)."""
    f6 = np.zeros(6)
    total = 0.0
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, f6)
        total += f6[0]
    return total


def measure_wall_stiffness(model, penetrations=(0.002, 0.01, 0.03), angles=(0.0, 0.3, -0.4)):
    """Measure MuJoCo's wall force against tip penetration at rest, right wall.

    Places the tip at each penetration (cart shifted, pole at each angle, zero velocity,
    zero input), runs ``mj_forward`` and reads the contact normal force.

    Returns:
        ``(pen (n,), force (n,), slope)``: penetrations [m], forces [N] and the least-squares
        slope through the origin [N/m] (the effective stiffness).
    """
    data = mujoco.MjData(model)
    d_wall = model.geom("wall_right").pos[0] - model.geom_size[model.geom("tip").id, 0]
    l_tip = -model.site("tip").pos[2]
    pens, forces = [], []
    for th in angles:
        for pen in penetrations:
            data.qpos[:] = [d_wall + pen - l_tip * np.sin(th), th]
            data.qvel[:] = 0.0
            data.ctrl[:] = 0.0
            mujoco.mj_forward(model, data)
            pens.append(pen)
            forces.append(wall_force(model, data))
    pens, forces = np.array(pens), np.array(forces)
    return pens, forces, float(pens @ forces / (pens @ pens))


def _rollout(model, x0, n: int, dt: float, force):
    """Step MuJoCo for n intervals of dt with a zero-order-hold input from ``force(k, state)``."""
    sub = int(round(dt / model.opt.timestep))
    if sub < 1 or abs(sub * model.opt.timestep - dt) > 1e-9 * max(dt, 1.0):
        raise SimulationError(
            f"dt={dt} s is not a multiple of the MuJoCo step {model.opt.timestep} s"
        )
    data = mujoco.MjData(model)
    data.qpos[:] = x0[:2]
    data.qvel[:] = x0[2:]
    mujoco.mj_forward(model, data)
    states = np.empty((n + 1, 4))
    u = np.empty(n)
    states[0] = x0
    for k in range(n):
        u[k] = force(k, states[k])
        data.ctrl[0] = u[k]
        mujoco.mj_step(model, data, nstep=sub)
        states[k + 1, :2] = data.qpos
        states[k + 1, 2:] = data.qvel
        if not np.all(np.isfinite(states[k + 1])):
            raise SimulationError(f"MuJoCo rollout diverged at step {k}")
    return states, u


def simulate_mujoco(model, x0, u: np.ndarray, dt: float) -> np.ndarray:
    """States (N+1, 4) of MuJoCo under the input ``u`` (N,) [N] held over intervals of dt [s]."""
    u = np.asarray(u, float).reshape(-1)
    states, _ = _rollout(model, np.asarray(x0, float), len(u), dt, lambda k, s: u[k])
    return states


def excite_mujoco(model, design: ExcitationDesign, rng, n: int, dt: float):
    """MuJoCo under the excitation design (see ``excite_model``); returns ``(states, u)``."""
    ref = design.reference(rng)
    return _rollout(model, np.zeros(4), n, dt, lambda k, s: design.force(ref, k * dt, s))
