"""Acrobot numbers read from its MJCF through MuJoCo's compiled model."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from tasks.acrobot.scenarios import Scenario
from tasks.models import path as model_path
from toolkit.errors import ModelError


@dataclass(frozen=True)
class AcrobotModel:
    """An acrobot's compiled MuJoCo model and the numbers of its (equal) links.

    Attributes:
        mj: the compiled model (qpos = (q1, q2), qvel = (v1, v2), ctrl = elbow torque).
        m: link mass [kg].
        l: link length, joint to joint [m].
        lc: joint to link centre of mass [m].
        I: link inertia about its centre of mass, on the hinge axis [kg·m²].
        u_max: elbow torque bound [N·m].
        g: gravity [m/s²].
    """

    mj: mujoco.MjModel = field(repr=False, compare=False)
    m: float
    l: float
    lc: float
    I: float
    u_max: float
    g: float


def load_model(scenario: Scenario) -> AcrobotModel:
    """Compile ``models/acrobot/<scenario.model>`` and read its numbers.

    Raises:
        ModelError: not two equal hinge links hanging down with one symmetric elbow motor.
    """
    mj = mujoco.MjModel.from_xml_path(str(model_path("acrobot", scenario.model)))
    b1, b2 = mj.body("link1"), mj.body("link2")
    if mj.nq != 2 or mj.nu != 1 or mj.actuator_trnid[0, 0] != mj.joint("elbow").id:
        raise ModelError(f"{scenario.model}: expected two hinges and one motor at the elbow")
    lo, hi = mj.actuator_ctrlrange[0]
    if not mj.actuator_ctrllimited[0] or lo != -hi or mj.actuator_gear[0, 0] != 1.0:
        raise ModelError(f"{scenario.model}: the motor needs a symmetric ctrlrange and gear 1")
    same = (
        b1.mass[0] == b2.mass[0]
        and np.array_equal(b1.ipos, b2.ipos)
        and np.array_equal(b1.inertia, b2.inertia)
        and np.array_equal(b1.iquat, [1, 0, 0, 0])
        and np.array_equal(b2.iquat, [1, 0, 0, 0])
    )
    if not same or np.any(b1.ipos[:2]) or np.any(b2.pos[:2]) or np.any(mj.dof_damping):
        raise ModelError(f"{scenario.model}: the planner models two equal undamped links")
    return AcrobotModel(
        mj=mj,
        m=float(b1.mass[0]),
        l=float(-b2.pos[2]),
        lc=float(-b1.ipos[2]),
        I=float(b1.inertia[1]),
        u_max=float(hi),
        g=float(-mj.opt.gravity[2]),
    )
