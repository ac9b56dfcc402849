"""Inverse kinematics of the pushing arm: tool tip at a point, tool vertical, posture closest."""

from __future__ import annotations

import casadi as ca
import numpy as np

from tasks.arm_pushing.model import HAND, TIP_SITE, ArmPushingModel
from toolkit.errors import InfeasibleError

HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
"""Franka's ready posture [rad] (hand pointing down): the posture every IK stays closest to."""


def tool_task(model: ArmPushingModel, q):
    """Tip position (3,) [m] and the x, y components of the tool axis (2,) at q (casadi)."""
    R = model.robot.frame_rotation(HAND, q)
    return model.robot.frame_position(TIP_SITE, q), R[:2, 2]


class ToolIK:
    """Tool-tip IK of the model's arm as a small casadi/Ipopt problem, built once.

    Minimises |W (q - q_ref)|^2 subject to tip(q) = p, the tool axis vertical and the joint
    limits shrunk by ``limit_margin``.

    Args:
        model: the arm-pushing model.
        limit_margin: distance kept from the joint limits [rad].
    """

    def __init__(self, model: ArmPushingModel, limit_margin: float = 0.05) -> None:
        self.model = model
        nq = model.robot.nq
        q = ca.SX.sym("q", nq)
        p = ca.SX.sym("p", 3)
        qr = ca.SX.sym("qr", nq)
        tip, axis = tool_task(model, q)
        w = np.r_[np.ones(nq - 1), 0.2]  # the flange joint (the last) weighted least
        nlp = {"x": q, "p": ca.vertcat(p, qr), "f": ca.sumsqr(w * (q - qr)),
               "g": ca.vertcat(tip - p, axis)}  # fmt: skip
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": 1e-10, "ipopt.max_iter": 200}  # fmt: skip
        self.solver = ca.nlpsol("tool_ik", "ipopt", nlp, opts)
        self.lbx = model.q_lo + limit_margin
        self.ubx = model.q_hi - limit_margin
        task = ca.vertcat(tip, axis)
        self._task = ca.Function("tool_task", [q], [task])
        self._both = ca.Function("tool_task_and_jac", [q], [task, ca.jacobian(task, q)],
                                 {"cse": True})  # fmt: skip

    def solve(self, p, q_ref=HOME, q_init=None) -> np.ndarray:
        """Joint angles [rad] putting the tip at p [m] with the tool vertical.

        Raises:
            InfeasibleError: if no such configuration within the limits was found.
        """
        q_ref = np.asarray(q_ref, dtype=float)
        x0 = q_ref if q_init is None else np.asarray(q_init, dtype=float)
        sol = self.solver(x0=np.clip(x0, self.lbx, self.ubx), p=np.r_[p, q_ref], lbx=self.lbx,
                          ubx=self.ubx, lbg=0.0, ubg=0.0)  # fmt: skip
        q = np.array(sol["x"]).ravel()
        err = float(np.abs(np.array(self._task(q)).ravel() - np.r_[p, 0, 0]).max())
        if not self.solver.stats()["success"] or err > 1e-6:
            raise InfeasibleError(
                f"the tool tip cannot reach ({', '.join(f'{v:.3f}' for v in p)}) with the tool "
                f"vertical within the joint limits (IK error {err:.1e} m)"
            )
        return q

    def path(self, points, q_ref=HOME) -> np.ndarray:
        """IK along a path of tip points (K, 3) [m], each warm-started from the last (K, 7)."""
        out, q = [], None
        for p in np.asarray(points, dtype=float):
            q = self.solve(p, q_ref, q)
            out.append(q)
        return np.array(out)

    def step(self, q, p, v, dt: float, q_post, gain: float = 20.0, post: float = 1.0,
             avoid=None, qdot_max=None):  # fmt: skip
        """One differential-IK step: joint velocity [rad/s] moving the tip along v [m/s].

        Damped least squares on the 5 task rows (tip position and tool axis) with a
        feedback ``gain`` [1/s] on their error and a null-space pull towards ``q_post``
        plus ``avoid(q)`` (a joint velocity [rad/s], e.g. away from obstacles), also
        projected into the null space so that the tip is not disturbed. With ``qdot_max``
        (7,) [rad/s] the null-space part is shortened first so that the sum keeps within
        it, and only then the whole (the tip's motion is kept over the posture's).

        Returns:
            (q_next [rad], qdot [rad/s]).
        """
        q = np.asarray(q, dtype=float)
        task, J = self._both(q)
        e = np.r_[p, 0.0, 0.0] - np.array(task).ravel()
        J = np.array(J)
        rate = np.r_[v, 0.0, 0.0] + gain * e
        Jp = J.T @ np.linalg.inv(J @ J.T + 1e-6 * np.eye(5))
        pull = post * (np.asarray(q_post) - q)
        if avoid is not None:
            pull = pull + avoid(q)
        null = (np.eye(J.shape[1]) - Jp @ J) @ pull
        move = Jp @ rate
        if qdot_max is not None:
            null = null * null_share(move, null, np.asarray(qdot_max, dtype=float))
            qdot = move + null
            qdot = qdot * min(1.0, float(np.min(qdot_max / (np.abs(qdot) + 1e-12))))
        else:
            qdot = move + null
        return q + dt * qdot, qdot


def null_share(task: np.ndarray, null: np.ndarray, limit: np.ndarray) -> float:
    """Largest a in [0, 1] with |task + a null| <= limit in every joint where |task| <= limit."""
    a = 1.0
    for t, n, m in zip(task, null, limit, strict=True):
        if abs(n) > 1e-12 and abs(t) <= m:
            a = min(a, (np.sign(n) * m - t) / n)
    return float(max(a, 0.0))
