"""IK of the cell's arms: grasp site on a point, gripper down, hand along the line of centres."""

from __future__ import annotations

import casadi as ca
import numpy as np

from tasks.arm_belt.model import Arm
from tasks.arm_belt.scene import GRASP_SITE
from toolkit.errors import InfeasibleError

#: Franka's ready posture [rad] (gripper down, hand in front of the base): the first reference.
HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
#: Joint-limit margin kept by the IK guess [rad].
LIMIT_MARGIN = 0.05
#: Weight of the hand's yaw term: the hand's long (y) axis across the drive costs this much.
YAW_WEIGHT = 1.0


def hand_frame(arm: Arm, q):
    """Grasp point (3,) [m] and rotation (3, 3) of the hand at q (casadi or numpy)."""
    return arm.robot.frame_pose(GRASP_SITE, q)


def yaw_error(R, ew):
    """How far the hand's long axis is from the drive's line of centres: (R[:, 1] . ew)^2."""
    return (R[0, 1] * ew[0] + R[1, 1] * ew[1]) ** 2


class GraspIK:
    """IK of one arm as a small casadi/Ipopt problem, built once.

    Minimises ``|q - q_ref|^2 + YAW_WEIGHT yaw_error`` subject to the grasp site at p, the
    gripper axis pointing down and the joint limits shrunk by LIMIT_MARGIN.

    Args:
        arm: The arm.
        ew: Unit vector (2,) across the drive's line of centres.
    """

    def __init__(self, arm: Arm, ew: np.ndarray) -> None:
        self.arm = arm
        q, p, qr = ca.SX.sym("q", 7), ca.SX.sym("p", 3), ca.SX.sym("qr", 7)
        w = ca.SX.sym("w", 2)
        pos, R = hand_frame(arm, q)
        f = ca.sumsqr(q - qr) + YAW_WEIGHT * yaw_error(R, w)
        nlp = {"x": q, "p": ca.vertcat(p, qr, w), "f": f, "g": ca.vertcat(pos - p, R[:2, 2])}
        self.ew = np.asarray(ew, dtype=float)
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": 1e-10, "ipopt.max_iter": 300}  # fmt: skip
        self.solver = ca.nlpsol(f"ik_{arm.name}", "ipopt", nlp, opts)
        self.lbx, self.ubx = arm.q_lo + LIMIT_MARGIN, arm.q_hi - LIMIT_MARGIN

    def solve(self, p, q_ref=HOME, turn: float = 0.0) -> np.ndarray | None:
        """Joint angles [rad] with the grasp site at p [m], or None if none was found.

        Args:
            p: Grasp point [m].
            q_ref: Posture to stay close to [rad].
            turn: The hand's long axis is wanted ``turn`` [rad] off the line of centres.
        """
        q_ref = np.clip(np.asarray(q_ref, dtype=float), self.lbx, self.ubx)
        c, s = np.cos(turn), np.sin(turn)
        w = np.array([c * self.ew[0] - s * self.ew[1], s * self.ew[0] + c * self.ew[1]])
        sol = self.solver(x0=q_ref, p=np.r_[p, q_ref, w], lbx=self.lbx, ubx=self.ubx, lbg=0,
                          ubg=0)  # fmt: skip
        q = np.asarray(sol["x"]).ravel()
        pos, R = hand_frame(self.arm, q)
        err = np.linalg.norm(np.asarray(pos).ravel() - p) + np.linalg.norm(np.asarray(R)[:2, 2])
        return q if self.solver.stats()["success"] and err < 1e-6 else None

    def path(self, points: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
        """Joint angles (K, 7) [rad] along points (K, 3) [m], each solve from the previous.

        Args:
            points: Grasp points [m].
            start: Joint angles at the first point [rad] (None: solved from HOME).

        Raises:
            InfeasibleError: A point the arm cannot reach (named with its distance to the base).
        """
        out, ref = [], HOME
        for k, p in enumerate(np.asarray(points, dtype=float)):
            q = start if k == 0 and start is not None else self.solve(p, ref)
            if q is None and k > 0:
                q = self.solve(p, HOME)
            if q is None:
                dist = np.linalg.norm(p[:2] - self.arm.base[:2])
                raise InfeasibleError(
                    f"the {self.arm.name} arm cannot reach its grasp point {np.round(p, 3)} "
                    f"(node {k}, {dist:.3f} m from its base) with the gripper down"
                )
            out.append(q)
            ref = q
        return np.array(out)
