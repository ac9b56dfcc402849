"""Dry joint friction as complementarity: a pendulum with frictionloss rests where MuJoCo's does."""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np
import pytest

from toolkit.dry_friction import DryFrictionError, add_dry_friction, add_robot_dry_friction
from toolkit.problem import Problem
from toolkit.robot.model import Robot
from toolkit.solve import solve

PENDULUM = """<mujoco><option timestep="0.001"/><worldbody><body name="arm">
  <joint name="hinge" axis="0 1 0" damping="{damping}" frictionloss="{friction}"
         solimpfriction="0.99 0.999 0.001"/>
  <geom type="sphere" pos="0 0 -0.5" size="0.02" mass="1"/></body></worldbody></mujoco>"""


def mujoco_rest(robot: Robot, theta0: float, duration: float) -> tuple[float, float]:
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    d.qpos[0] = theta0
    while d.time < duration - 1e-9:
        mujoco.mj_step(m, d)
    return float(d.qpos[0]), float(d.qvel[0])


def planned_fall(robot: Robot, theta0: float, duration: float, N: int):
    """The toolkit's plan of the unactuated fall: M a + b = friction, from rest at theta0."""
    prob = Problem("fall")
    q = prob.state("q", 1, initial=theta0)
    v = prob.state("v", 1, initial=0.0)
    ph = prob.phase("fall", N=N, duration=duration)
    friction = add_robot_dry_friction(ph, robot, v)
    ph.ode(q, v)
    ph.dae(robot.rnea(q, v, prob.der(v)) - friction.torque)
    ph.running_cost(1e-6 * friction.force**2)
    return solve(prob), friction


@pytest.mark.parametrize(
    ("damping", "duration", "N", "tol"),
    [(2.2, 4.0, 100, 2e-3), (1.2, 3.0, 300, 1e-2)],
    ids=["critically_damped", "one_overshoot"],
)
def test_a_pendulum_with_frictionloss_planned_by_the_toolkit_rests_where_mujocos_does(
    damping, duration, N, tol
):
    robot = Robot.from_mjcf(PENDULUM.format(damping=damping, friction=1.0), geometry=False)
    assert robot.frictionloss.tolist() == [1.0] and robot.ignored == []
    theta_mj, omega_mj = mujoco_rest(robot, 1.0, duration)
    plan, friction = planned_fall(robot, 1.0, duration, N)
    assert plan.status == "solved"
    q, v = plan.x("q").ravel(), plan.x("v").ravel()
    f = plan.arrays["fall/fall_dry_f"].ravel()
    gravity = 1.0 * 9.81 * 0.5 * np.sin(q[-1])  # m g l sin(theta) [N m]
    assert abs(q[-1] - theta_mj) < tol and abs(omega_mj) < 1e-3  # both at rest, same place
    assert abs(v[-1]) < 1e-4 and abs(gravity) < 1.0 + 1e-3  # at rest in the sticking zone
    assert f[-1] == pytest.approx(gravity, abs=1e-3)  # friction holds gravity, |f| <= F
    moving = np.abs(v[1:]) > 1e-3
    assert np.allclose(f[moving], -np.sign(v[1:][moving]), atol=1e-5)  # sliding: f = -F sign(v)


def test_the_helper_adds_the_variables_bounds_and_two_pairs_per_frictional_row():
    prob = Problem("p")
    v = prob.state("v", 2)
    ph = prob.phase("ph", N=5, duration=1.0)
    out = add_dry_friction(ph, np.eye(2), v, [0.5, 2.0], labels=("a", "b"))
    assert len(ph.pairs) == 4 and out.names == ("a", "b")
    blk = prob.blocks["ph_dry_f"]
    assert blk.lb.tolist() == [-0.5, -2.0] and blk.ub.tolist() == [0.5, 2.0]
    assert prob.blocks["ph_dry_fwd"].lb.tolist() == [0.0, 0.0]
    assert ca.Function("t", [out.force], [out.torque])([1.0, 2.0]).full().ravel().tolist() == [
        1.0, 2.0
    ]  # fmt: skip


def test_bad_friction_input_is_refused_naming_the_problem():
    prob = Problem("p")
    v = prob.state("v", 2)
    ph = prob.phase("ph", N=5, duration=1.0)
    with pytest.raises(DryFrictionError, match="finite positive bounds"):
        add_dry_friction(ph, np.eye(2), v, [0.5, 0.0])
    with pytest.raises(DryFrictionError, match="v has 2 entries, rows have 3 columns"):
        add_dry_friction(ph, np.eye(3), v, [1.0, 1.0, 1.0])
    robot = Robot.from_mjcf(PENDULUM.format(damping=0.1, friction=0.0), geometry=False)
    with pytest.raises(DryFrictionError, match="no joint or tendon frictionloss"):
        add_robot_dry_friction(ph, robot, v[:1])


def test_tendon_frictionloss_becomes_a_row_of_the_tendons_moment_arms():
    from pathlib import Path

    path = Path(__file__).resolve().parent / "data" / "models" / "good" / "couplings.xml"
    robot = Robot.from_mjcf(path, geometry=False)
    prob = Problem("p")
    v = prob.state("v", robot.nv)
    out = add_robot_dry_friction(prob.phase("ph", N=2, duration=1.0), robot, v)
    assert out.names == ("shoulder", "slide_a", "tendon differential")
    assert out.bounds.tolist() == [0.2, 0.5, 0.1]
    torque = ca.Function("t", [out.force], [out.torque])([0.0, 0.0, 1.0]).full().ravel()
    assert torque.tolist() == robot.tendons[1].moment.tolist()  # J^T f for the tendon row
