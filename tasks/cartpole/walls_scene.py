"""MJCF of the soft-wall cart-pole, written from its parameters, and MuJoCo data from it.

How the walls are matched to the planner's stiffness k: each wall is a static plane and the
pole tip a sphere; a frictionless contact pair (condim 1) joins them with constant impedance
``solimp = (d, d, ...)``, ``d = 1e-4`` (MuJoCo's minimum) and the direct form
``solref = (-k * A0, 0)``, where ``A0 = body_invweight0`` of the pole is the inverse-mass
approximation MuJoCo uses for the contact's regulariser ``R = (1 - d) / d * A0``. MuJoCo's
contact force is then ``f = (k A0 d r + d a0) / (d A + (1 - d) A0)`` for penetration r,
i.e. ``k r`` up to a relative ``O(d)`` = 1e-4 (``measure_wall_stiffness`` checks it). The
planes sit at ``+-(d_wall + r_tip)`` so the contact starts when the tip centre reaches
``+-d_wall``, the planner's gap = 0.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from tasks.cartpole.problem import G
from tasks.cartpole.walls_data import ExcitationDesign, WallCartPoleParams
from tasks.models import path as model_path
from toolkit.errors import SimulationError
from toolkit.fileio import atomic_write_text

SCENE = model_path("cartpole_walls")
TIP_RADIUS = 0.02  # [m]
IMPEDANCE = 1e-4  # MuJoCo's minimum constraint impedance (mjMINIMP)
HEIGHT = 1.0  # rail height [m]


def build_spec(params: WallCartPoleParams, timestep: float = 2e-4, wall_solref0: float = -1.0):
    """Build the MjSpec of the cart-pole with soft walls.

    Args:
        params: Masses, lengths, wall distance and stiffness (the one source of them).
        timestep: MuJoCo time step [s].
        wall_solref0: First ``solref`` entry of the tip-wall pairs (direct form, negative);
            ``compile_model`` sets it to ``-k * A0``.

    Returns:
        The ``mujoco.MjSpec``.
    """
    spec = mujoco.MjSpec()
    spec.modelname = "cartpole_walls"
    spec.option.timestep = timestep
    spec.option.gravity = [0.0, 0.0, -G]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    world = spec.worldbody
    off = params.d + TIP_RADIUS
    for side, sign in (("right", 1.0), ("left", -1.0)):
        world.add_geom(
            name=f"wall_{side}",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            pos=[sign * off, 0.0, HEIGHT],
            zaxis=[-sign, 0.0, 0.0],
            size=[1.0, 0.3, 0.05],
            contype=0,
            conaffinity=0,
            rgba=[0.6, 0.6, 0.7, 0.4],
        )
    world.add_geom(
        name="rail",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[-1.0, 0.0, HEIGHT, 1.0, 0.0, HEIGHT],
        size=[0.005, 0, 0],
        contype=0,
        conaffinity=0,
        density=0.0,
    )
    root = world.add_body(name="cartpole", pos=[0.0, 0.0, HEIGHT])  # jointless root (Pinocchio)
    cart = root.add_body(name="cart", mass=params.mc, ipos=[0, 0, 0], inertia=[0.01, 0.01, 0.01])
    cart.explicitinertial = True
    cart.add_joint(name="slider", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0])
    cart.add_geom(
        name="cart",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.1, 0.05, 0.04],
        contype=0,
        conaffinity=0,
        density=0.0,
        rgba=[0.2, 0.4, 0.8, 1],
    )
    pole = cart.add_body(
        name="pole",
        mass=params.mp,
        ipos=[0.0, 0.0, -params.lc],
        inertia=[params.inertia + 1e-9, params.inertia + 1e-9, 1e-9],
    )
    pole.explicitinertial = True
    # axis -y: theta > 0 moves the tip to +x, tip at x + l sin(theta), theta = 0 hangs down
    pole.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, -1.0, 0.0])
    pole.add_geom(
        name="pole",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, 0, 0, 0, -params.l],
        size=[0.01, 0, 0],
        contype=0,
        conaffinity=0,
        density=0.0,
        rgba=[0.9, 0.5, 0.1, 1],
    )
    pole.add_geom(
        name="tip",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        pos=[0, 0, -params.l],
        size=[TIP_RADIUS, 0, 0],
        contype=0,
        conaffinity=0,
        density=0.0,
        rgba=[0.8, 0.1, 0.1, 1],
    )
    pole.add_site(name="tip", pos=[0, 0, -params.l])
    for side in ("right", "left"):
        spec.add_pair(
            name=f"tip_{side}",
            geomname1="tip",
            geomname2=f"wall_{side}",
            condim=1,
            solref=[wall_solref0, 0.0],
            solimp=[IMPEDANCE, IMPEDANCE, 0.001, 0.5, 2.0],
        )
    spec.add_actuator(
        name="push", target="slider", trntype=mujoco.mjtTrn.mjTRN_JOINT, gear=[1, 0, 0, 0, 0, 0]
    )
    return spec


def compile_model(params: WallCartPoleParams, timestep: float = 2e-4):
    """Compile the MJCF with the wall stiffness matched to ``params.k``.

    Returns:
        ``(spec, model)``: the MjSpec (its XML is ``spec.to_xml()``) and the compiled model.
    """
    spec = build_spec(params, timestep)
    model = spec.compile()
    a0 = float(model.body_invweight0[model.body("pole").id, 0])
    for pair in spec.pairs:
        pair.solref = [-params.k * a0, 0.0]
    model = spec.compile()
    return spec, model


def write_scene(params: WallCartPoleParams, path: str | Path = SCENE) -> Path:
    """Write the MJCF for ``params`` to ``path`` atomically; returns the path."""
    spec, _ = compile_model(params)
    return atomic_write_text(path, spec.to_xml())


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
    d_wall = model.geom("wall_right").pos[0] - TIP_RADIUS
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
