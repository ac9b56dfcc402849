"""A plan as a joint path: the joint-space MPCC's states, or a slider-level plan mapped by IK."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tasks.arm_pushing.model import TIP_SITE, ArmPushingModel
from tasks.arm_pushing.problem import contact_force
from tasks.arm_pushing.scenarios import Scenario
from toolkit.plan import Plan

PREFIX = "arm/"
"""Plan arrays of a joint path stored beside a slider-level plan (mode sequences)."""


@dataclass
class JointPath:
    """Joint references of a push on a time grid.

    Attributes:
        t: node times (K,) [s].
        q: joint angles (K, 7) [rad].
        v: joint velocities (K, 7) [rad/s].
        a: joint accelerations per interval (K-1, 7) [rad/s^2].
        f: planned tip force on the slider per interval, world x, y (K-1, 2) [N].
        x: slider poses (K, 3) [m, m, rad].
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    f: np.ndarray
    x: np.ndarray

    def torques(self, model: ArmPushingModel) -> np.ndarray:
        """rnea(q, v, a) + J^T f per interval at the interval ends (K-1, 7) [N m]."""
        out = []
        for k in range(len(self.a)):
            q = self.q[k + 1]
            J = model.robot.frame_jacobian(TIP_SITE, q)[:2]
            out.append(model.robot.rnea(q, self.v[k + 1], self.a[k]) + J.T @ self.f[k])
        return np.array(out)

    def store(self, plan: Plan) -> None:
        """Keep the path in a plan's arrays (saved with it)."""
        for name in ("t", "q", "v", "a", "f", "x"):
            plan.arrays[PREFIX + name] = np.asarray(getattr(self, name), dtype=float)


def joint_path(plan: Plan, sc: Scenario, model: ArmPushingModel) -> JointPath:
    """The joint path of a plan: stored arrays (mode sequences) or the MPCC's trajectories."""
    if PREFIX + "q" in plan.arrays:
        a = plan.arrays
        return JointPath(*(np.asarray(a[PREFIX + n]) for n in ("t", "q", "v", "a", "f", "x")))
    x, fn, ft = plan.x("x"), plan.u("fn")[:, 0], plan.u("ft")[:, 0]
    f = [np.array(contact_force(model, ca.DM(xk[:3]), xk[3], a, b, sc.faces[0])).ravel()
         for xk, a, b in zip(x[1:], fn, ft, strict=True)]  # fmt: skip
    return JointPath(plan.t(), plan.x("q"), plan.x("v"), plan.u("a"), np.array(f), x[:, :3])
