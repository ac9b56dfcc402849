"""Equality constraints of an MJCF robot as holonomic rows: a coupled fall planned like MuJoCo's."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from toolkit.holonomic import HolonomicError, add_equality_constraints
from toolkit.problem import Problem
from toolkit.robot.model import Robot
from toolkit.solve import solve

COUPLED = """<mujoco><option timestep="0.0005"/><worldbody>
  <body name="a" pos="0 0 1"><joint name="j1" axis="0 1 0" damping="0.1"/>
    <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/>
    <body name="b" pos="0.3 0 0"><joint name="j2" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body></body>
  </worldbody><equality>
  <joint name="half" joint1="j2" joint2="j1" polycoef="0 0.5 0 0 0" solref="0.002 1"/>
  </equality></mujoco>"""


def planned_fall(robot: Robot, duration: float, N: int):
    prob = Problem("fall")
    q = prob.state("q", 2, initial=[0.0, 0.0])
    v = prob.state("v", 2, initial=[0.0, 0.0])
    ph = prob.phase("fall", N=N, duration=duration)
    held = add_equality_constraints(ph, robot, q)
    ph.ode(q, v)
    ph.dae(robot.rnea(q, v, prob.der(v)) - held.torque)
    return solve(prob), held


def test_a_joint_coupled_arm_falls_as_in_mujoco_with_the_coupling_held_exactly():
    robot = Robot.from_mjcf(COUPLED, geometry=False)
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    while d.time < 0.6 - 1e-9:
        mujoco.mj_step(m, d)
    errors = []
    for N in (60, 240):
        plan, held = planned_fall(robot, 0.6, N)
        assert plan.status == "solved" and held.rows == ("half",)
        q = plan.x("q")
        assert np.abs(q[:, 1] - 0.5 * q[:, 0]).max() < 1e-8  # the coupling, at every node
        errors.append(np.abs(q[-1] - d.qpos).max())
    assert errors[1] < 0.02 and errors[1] < 0.35 * errors[0]  # first order in dt, towards MuJoCo
    lam = plan.arrays["fall/fall_eq"].ravel()
    assert np.abs(lam).max() > 0.1  # the coupling carries load


def test_a_robot_without_active_equalities_is_refused_by_name():
    robot = Robot.from_mjcf(COUPLED.replace('solref="0.002 1"', 'active="false"'), geometry=False)
    prob = Problem("p")
    q = prob.state("q", 2)
    ph = prob.phase("ph", N=3, duration=1.0)
    with pytest.raises(HolonomicError, match="no active equality"):
        add_equality_constraints(ph, robot, q)


COMBINED = """<mujoco><option timestep="0.0005"/><worldbody>
  <body name="a" pos="0 0 1"><joint name="j1" axis="0 1 0" damping="0.3" stiffness="2"
      springref="0.2" frictionloss="0.4" solimpfriction="0.99 0.999 0.001"/>
    <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/>
    <body name="b" pos="0.3 0 0"><joint name="j2" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body></body>
  </worldbody>
  <tendon><fixed name="t" damping="0.5"><joint joint="j1" coef="1"/><joint joint="j2" coef="1"/>
  </fixed></tendon>
  <equality><joint name="half" joint1="j2" joint2="j1" polycoef="0 0.5 0 0 0" solref="0.002 1"/>
  </equality></mujoco>"""


def test_springs_dry_friction_a_tendon_damper_and_a_joint_equality_rest_where_mujoco_rests():
    from toolkit.dry_friction import add_robot_dry_friction

    robot = Robot.from_mjcf(COMBINED, geometry=False)
    assert robot.ignored == [] and len(robot.elements.springs) == 1 and robot.tendons
    m, d = robot.mj_model, mujoco.MjData(robot.mj_model)
    while d.time < 4.0 - 1e-9:
        mujoco.mj_step(m, d)
    prob = Problem("rest")
    q = prob.state("q", 2, initial=[0.0, 0.0])
    v = prob.state("v", 2, initial=[0.0, 0.0])
    ph = prob.phase("fall", N=100, duration=4.0)
    held = add_equality_constraints(ph, robot, q)
    friction = add_robot_dry_friction(ph, robot, v)
    ph.ode(q, v)
    ph.dae(robot.rnea(q, v, prob.der(v)) - held.torque - friction.torque)
    ph.running_cost(1e-6 * friction.force**2)
    plan = solve(prob)
    assert plan.status == "solved"
    q_end, v_end = plan.x("q")[-1], plan.x("v")[-1]
    # MuJoCo's soft friction and equality still creep (~2e-3 rad/s); the plan has stopped
    assert np.abs(q_end - d.qpos).max() < 5e-3 and np.abs(v_end).max() < 1e-4
    assert abs(q_end[1] - 0.5 * q_end[0]) < 1e-8
    f = plan.arrays["fall/fall_dry_f"].ravel()
    assert abs(f[-1]) < 0.4 + 1e-9 and np.abs(f[:10]).min() > 0.4 - 1e-4  # slid, then held
