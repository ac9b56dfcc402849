"""Cart-pole numbers read from its MJCF through MuJoCo's compiled model."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from tasks.cartpole.dynamics import CartPoleParams, SoftWalls
from tasks.models import path as model_path
from toolkit.errors import ModelError

#: A pole inertia below this fraction of mp·lc² is a point mass (MuJoCo needs a positive one).
POINT_MASS = 1e-6


@dataclass(frozen=True)
class CartPoleModel:
    """A cart-pole's compiled MuJoCo model and the numbers the planner uses.

    Attributes:
        mj: the compiled model (qpos = (x, θ), qvel = (ẋ, θ̇), ctrl = force on the cart).
        params: masses, lengths, force bound and gravity (``x_max`` from the scenario).
        walls: wall distance and stiffness, or None.
    """

    mj: mujoco.MjModel = field(repr=False, compare=False)
    params: CartPoleParams
    walls: SoftWalls | None = None


def read_model(mj: mujoco.MjModel, x_max: float = 2.0) -> CartPoleModel:
    """Read the numbers of a compiled cart-pole (bodies cart, pole; site tip; motor push).

    Raises:
        ModelError: the model is not a slider + hinge cart-pole with one symmetric motor.
    """
    if mj.nq != 2 or mj.nu != 1 or mj.actuator_trnid[0, 0] != mj.joint("slider").id:
        raise ModelError("expected a slider and a hinge, and one motor on the slider")
    lo, hi = mj.actuator_ctrlrange[0]
    if not mj.actuator_ctrllimited[0] or lo != -hi or mj.actuator_gear[0, 0] != 1.0:
        raise ModelError("the motor needs a symmetric ctrlrange and gear 1")
    if np.any(mj.dof_damping):
        raise ModelError("the planner's cart-pole has no joint damping")
    pole = mj.body("pole")
    lc = float(-pole.ipos[2])
    inertia = float(pole.inertia[1])
    par = CartPoleParams(
        mc=float(mj.body("cart").mass[0]),
        mp=float(pole.mass[0]),
        l=float(-mj.site("tip").pos[2]),
        lc=lc,
        I=0.0 if inertia <= POINT_MASS * pole.mass[0] * lc**2 else inertia,
        u_max=float(hi),
        x_max=float(x_max),
        g=float(-mj.opt.gravity[2]),
    )
    walls = None
    if mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, "wall_right") >= 0:
        walls = SoftWalls(d=wall_distance(mj), k=set_wall_stiffness(mj))
    return CartPoleModel(mj, par, walls)


def load_model(scenario) -> CartPoleModel:
    """Compile ``models/cartpole/<scenario.model>`` and read its numbers."""
    mj = mujoco.MjModel.from_xml_path(str(model_path("cartpole", scenario.model)))
    return read_model(mj, scenario.x_max)


def wall_distance(mj: mujoco.MjModel) -> float:
    """Distance [m] from the origin at which the tip centre meets the right wall.

    The plane's position minus the tip radius, rounded to 1 nm (drops the floating-point
    residue of subtracting two decimals, e.g. 0.17 − 0.02 = 0.15000000000000002).
    """
    return round(float(mj.geom("wall_right").pos[0] - mj.geom_size[mj.geom("tip").id, 0]), 9)


def set_wall_stiffness(mj: mujoco.MjModel, k: float | None = None) -> float:
    """Make MuJoCo's tip-wall contact a spring of stiffness k [N/m] (default: the MJCF's).

    Each wall is a plane and the tip a sphere; a frictionless pair (condim 1) joins them with
    constant impedance ``solimp = (d, d, ...)``, ``d = 1e-4`` (MuJoCo's minimum) and the
    direct ``solref = (−k·A0, 0)``, A0 the pole's ``body_invweight0`` (MuJoCo's inverse-mass
    approximation in the contact regulariser); the contact force is then k times the
    penetration up to a relative O(d) (``tasks.cartpole.walls_scene.measure_wall_stiffness``
    measures it). The MJCF keeps k as the custom number ``wall_stiffness``.

    Returns:
        The stiffness set [N/m].
    """
    if k is None:
        if mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_NUMERIC, "wall_stiffness") < 0:
            raise ModelError("walls need the custom numeric 'wall_stiffness' [N/m]")
        k = float(mj.numeric("wall_stiffness").data[0])
    a0 = float(mj.body_invweight0[mj.body("pole").id, 0])
    mj.pair_solref[:] = [-k * a0, 0.0]
    return float(k)
