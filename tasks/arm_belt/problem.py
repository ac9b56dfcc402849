"""The arms' joint-space problem: both grasp points on the belt plan's hand paths, within limits."""

from __future__ import annotations

import casadi as ca
import numpy as np

from tasks.arm_belt.clearance import Pair, pose_function
from tasks.arm_belt.ik import hand_frame, yaw_error
from tasks.arm_belt.model import ArmBeltModel
from tasks.arm_belt.reference import Reference
from tasks.arm_belt.scene import GRASP_SITE
from toolkit.problem import Problem
from toolkit.solve import SolveOptions

#: Bound on the planned joint accelerations [rad/s^2] (the controls).
ACCEL_MAX = 20.0
#: Distance the plan keeps from the joint limits [rad].
LIMIT_MARGIN = 0.02
#: Share of the joint speed limits a plan may use.
SPEED_SHARE = 0.8
#: Cost weights: accelerations, the hand's yaw off the line of centres, posture (the guess).
W_ACCEL, W_YAW, W_POSTURE = 1e-3, 1.0, 1e-3
#: Weight of the clearance rows' slack [1/(m s)] (an exact L1 penalty: a row gives way only
#: where the hand paths leave the arms no room; the report measures what is left).
W_SLACK = 1e3
#: Largest tilt of the gripper axis from the vertical [rad] where the vertical hands leave the
#: wrists too close (:func:`tasks.arm_belt.solve.track`), and the cost weight of the tilt.
TILT_MAX, W_TILT = np.radians(20.0), 1.0
#: Trust region of a round: the joints stay within this of the linearisation point [rad].
TRUST = 0.3
#: Name of the tracking phase (from the grasp to the release).
PHASE = "carry"


def solve_options(max_iter: int = 500, expand: bool = False) -> SolveOptions:
    """Ipopt settings of the tracking problem (no complementarity: one step).

    Args:
        max_iter: Ipopt iterations.
        expand: Expand the NLP to SX: a slower build (about 5 s) for iterations several
            times faster, worth it for the tilted grippers' solves (hundreds of iterations).
    """
    return SolveOptions(
        ipopt={"max_iter": max_iter, "print_level": 0, "mu_strategy": "adaptive"},
        expand=expand,
    )


def torques(model: ArmBeltModel, i: int, q, v, a, pull):
    """Joint torques rnea(q, v, a) - J^T f [N m]: f the belt's pull on the grasp [N]."""
    arm = model.arms[i]
    J = arm.robot.frame_jacobian(GRASP_SITE, q)[:3, :]
    return arm.robot.rnea(q, v, a) - J.T @ pull


def _clearance_rows(ph, model: ArmBeltModel, qs, pairs: list[Pair], sig, slack):
    """Linearised Coal rows ``n . (w2(q) - w1(q)) + off + slack >= margin`` (signals per node).

    Returns:
        The rows' L1 penalty (running cost).
    """
    sc = model.scenario
    # every body's pose from one kinematics expression per arm (shared by all rows)
    cols = [pose_function(arm)(q) for arm, q in zip(model.arms, qs, strict=True)]

    def pose(i: int, b: int):
        return cols[i][:3, b], ca.reshape(cols[i][3:, b], 3, 3)

    for j, pair in enumerate(pairs):
        s = sig[j]
        p1, R1 = pose(pair.arm, pair.body)
        w1 = p1 + R1 @ s[3:6]
        if pair.arm_arm:
            p2, R2 = pose(1, pair.other)
            w2, margin = p2 + R2 @ s[6:9], sc.arm_margin
        else:
            ob = model.obstacles[pair.other]
            w2, margin = ob.position + ob.rotation @ s[6:9], sc.obstacle_margin
        ph.constraint(ca.dot(s[:3], w2 - w1) + s[9] + slack[j], margin, np.inf)
    return W_SLACK * ca.sum1(slack) if pairs else 0.0


def build_tracking(model: ArmBeltModel, ref: Reference, q0: list[np.ndarray],
                   pairs: list[Pair], tilt: float = 0.0) -> Problem:  # fmt: skip
    """The joint-space tracking problem of both arms on a belt plan's grasp paths.

    States: each arm's joint angles q [rad] and speeds v [rad/s]; controls: joint
    accelerations [rad/s^2]. At every node the grasp site is on its planned point (signal
    ``grasp_<arm>``) with the gripper pointing down (within ``tilt``, costed, if > 0); q
    within the joint limits less LIMIT_MARGIN, v within SPEED_SHARE of the speed limits,
    the torques rnea(q, v, a) - J^T f (f the belt's planned pull, signal ``pull_<arm>``)
    within the motors' limits, and the linearised Coal clearance of every pair in ``pairs``
    (signal ``clr_<j>``) at least the scenario's margins, less a slack (algebraic
    ``slack``, L1-penalised by W_SLACK).
    Cost: accelerations, the hand's yaw off the line of centres, the posture's distance to
    the guess (signal ``posture_<arm>``).

    Args:
        model: The model.
        ref: The grasp paths and pulls on the tracking grid.
        q0: Initial joint angles of the left and right arm [rad].
        pairs: The clearance pairs given rows.
        tilt: Largest tilt of the gripper axis from the vertical [rad] (0: vertical).
    """
    prob = Problem("arm_belt")
    N = len(ref.times) - 1
    ph = prob.phase(PHASE, N=N, duration=float(ref.times[-1]))
    qs, cost = [], 0.0
    for i, arm in enumerate(model.arms):
        n = arm.name
        q = prob.state(f"q_{n}", 7, lb=arm.q_lo + LIMIT_MARGIN, ub=arm.q_hi - LIMIT_MARGIN,
                       initial=q0[i])  # fmt: skip
        v = prob.state(f"v_{n}", 7, lb=-SPEED_SHARE * arm.v_max, ub=SPEED_SHARE * arm.v_max,
                       initial=np.zeros(7))  # fmt: skip
        a = prob.control(f"a_{n}", 7, lb=-ACCEL_MAX, ub=ACCEL_MAX, guess=0.0)
        grasp, pull, posture = (prob.signal(f"{k}_{n}", s) for k, s in
                                (("grasp", 3), ("pull", 3), ("posture", 7)))  # fmt: skip
        ph.ode(q, v)
        ph.ode(v, a)
        p, R = hand_frame(arm, q)
        ph.equation(p - grasp)
        if tilt > 0.0:  # tilting the hands apart parts the wrists, 0.2 m above the grasps
            ph.constraint(R[2, 2], -1.0, -np.cos(tilt))
            cost += W_TILT * (1.0 + R[2, 2])
        else:
            ph.equation(R[:2, 2])
        ph.constraint(torques(model, i, q, v, a, pull), -arm.effort, arm.effort)
        cost += W_ACCEL * ca.sumsqr(a) + W_YAW * yaw_error(R, ref.ew)
        cost += W_POSTURE * ca.sumsqr(q - posture)
        ph.constraint(q - posture, -TRUST, TRUST)
        prob.final_state(v, np.zeros(7))
        qs.append(q)
    sig = [prob.signal(f"clr_{j}", 10) for j in range(len(pairs))]
    slack = prob.algebraic("slack", max(1, len(pairs)), lb=0.0, ub=0.05, guess=0.0)
    cost += _clearance_rows(ph, model, qs, pairs, sig, slack)
    ph.running_cost(cost)
    return prob
