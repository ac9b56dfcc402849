"""Pendulum numbers read from its MJCF through MuJoCo's compiled model."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco

from tasks.models import path as model_path
from tasks.pendulum.scenarios import Scenario
from toolkit.errors import ModelError

#: A body's rotational inertia below this fraction of m·l² makes it a point mass: MuJoCo needs
#: a positive inertia, the planner's equations have none.
POINT_MASS = 1e-6


@dataclass(frozen=True)
class PendulumModel:
    """A pendulum's compiled MuJoCo model and the numbers the planner uses (a point mass).

    Attributes:
        mj: the compiled MuJoCo model (qpos = θ, qvel = ω, ctrl = u).
        m: mass [kg] (a point mass at the tip).
        l: pivot-to-mass distance [m].
        damping: viscous joint damping [N·m·s/rad].
        u_max: torque bound [N·m].
        g: gravity [m/s²].
        wall_d: wall distance from the pivot [m] (None: no walls).
        wall_k: wall stiffness [N/m] (None: no walls).
    """

    mj: mujoco.MjModel = field(repr=False, compare=False)
    m: float
    l: float
    damping: float
    u_max: float
    g: float
    wall_d: float | None = None
    wall_k: float | None = None


def load_model(scenario: Scenario) -> PendulumModel:
    """Compile ``models/pendulum/<scenario.model>`` and read its numbers.

    Raises:
        ModelError: the MJCF is not a hinge pendulum with its mass below the pivot and one
            symmetric torque motor (or walls without their stiffness).
    """
    mj = mujoco.MjModel.from_xml_path(str(model_path("pendulum", scenario.model)))
    pole = mj.body("pole")
    if mj.nq != 1 or mj.nu != 1 or mj.jnt_type[0] != mujoco.mjtJoint.mjJNT_HINGE:
        raise ModelError(f"{scenario.model}: expected one hinge and one motor")
    lo, hi = mj.actuator_ctrlrange[0]
    if not mj.actuator_ctrllimited[0] or lo != -hi or mj.actuator_gear[0, 0] != 1.0:
        raise ModelError(f"{scenario.model}: the motor needs a symmetric ctrlrange and gear 1")
    x, y, z = pole.ipos
    if x != 0.0 or y != 0.0 or z >= 0.0:
        raise ModelError(f"{scenario.model}: the pole's mass must hang below the pivot")
    if pole.inertia.max() > POINT_MASS * pole.mass[0] * z**2:
        raise ModelError(f"{scenario.model}: the pole must be a point mass (tiny inertia)")
    walls = {}
    if mj.ngeom and mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, "wall_right") >= 0:
        walls = _walls(mj)
    return PendulumModel(
        mj=mj,
        m=float(pole.mass[0]),
        l=float(-z),
        damping=float(mj.dof_damping[0]),
        u_max=float(hi),
        g=float(-mj.opt.gravity[2]),
        **walls,
    )


def _walls(mj: mujoco.MjModel) -> dict:
    """Wall distance and stiffness; sets the tip-wall pairs' solref to give force k·depth.

    MuJoCo's soft contact with constant impedance ``solimp = (d, d, ...)`` (d = 1e-4) and the
    direct ``solref = (-k·A0, 0)``, A0 the pole's ``body_invweight0``, pushes with ``k``
    times the penetration up to a relative O(d) (checked in the tests).
    """
    if mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_NUMERIC, "wall_stiffness") < 0:
        raise ModelError("walls need the custom numeric 'wall_stiffness' [N/m]")
    k = float(mj.numeric("wall_stiffness").data[0])
    a0 = float(mj.body_invweight0[mj.body("pole").id, 0])
    mj.pair_solref[:] = [-k * a0, 0.0]
    # plane minus tip radius, rounded to 1 nm (drops the residue of subtracting two decimals)
    d = round(float(mj.geom("wall_right").pos[0] - mj.geom_size[mj.geom("tip").id, 0]), 9)
    return {"wall_d": d, "wall_k": k}
