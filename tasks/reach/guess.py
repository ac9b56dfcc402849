"""Initial guess of the reach: goal inverse kinematics and a joint path through the waypoints."""

from __future__ import annotations

import numpy as np

from tasks.reach.model import EE, ReachModel
from tasks.reach.scenarios import Scenario


def goal_configuration(scenario: Scenario, model: ReachModel, seed) -> np.ndarray:
    """Joint angles [rad] placing the end effector at the goal (damped Newton from a seed)."""
    q = np.array(seed, dtype=float)
    goal = np.asarray(scenario.goal, dtype=float)
    for _ in range(100):
        err = goal - model.robot.frame_position(EE, q)[:2]
        if np.linalg.norm(err) < 1e-12:
            break
        J = model.robot.frame_jacobian(EE, q)[:2]
        step = J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(2), err)
        q = np.clip(q + step, model.q_lo, model.q_hi)
    return q


def guess_path(scenario: Scenario, model: ReachModel) -> np.ndarray:
    """Initial guess (N+1, 3) [rad]: piecewise linear in joint space, start -> vias -> goal IK."""
    sc = scenario
    pts = [np.asarray(sc.q_start, dtype=float), *(np.asarray(v, dtype=float) for v in sc.via)]
    pts.append(goal_configuration(sc, model, pts[-1]))
    knots = np.linspace(0.0, 1.0, len(pts))
    s = np.linspace(0.0, 1.0, sc.N + 1)
    P = np.array(pts)
    return np.column_stack([np.interp(s, knots, P[:, j]) for j in range(P.shape[1])])
