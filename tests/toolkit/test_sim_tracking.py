"""toolkit.sim.tracking: a plan tracked in MuJoCo with TVLQR, and contact forces read back."""

import casadi as ca
import mujoco
import numpy as np
import pytest

from toolkit.control.feedback import LinearFeedback
from toolkit.control.tracking import track_plan
from toolkit.errors import SimulationError
from toolkit.problem import Problem
from toolkit.sim.tracking import report, track
from toolkit.solve import Solver

M, L, B, G = 0.5, 0.4, 0.02, 9.81  # point mass [kg], arm [m], damping [N m s/rad], [m/s²]

HINGE = f"""
<mujoco>
  <option timestep="0.001" gravity="0 0 -{G}"/>
  <worldbody>
    <body name="arm">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="{B}"/>
      <inertial pos="0 0 -{L}" mass="{M}" diaginertia="1e-9 1e-9 1e-9"/>
      <geom type="sphere" size="0.02" pos="0 0 -{L}" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator><motor joint="hinge" ctrlrange="-5 5"/></actuator>
</mujoco>
"""


def _plan(N=60, T=1.5, target=1.2):
    """Swing the point mass from hanging to ``target`` [rad] at rest (about the MJCF's y axis).

    MuJoCo's hinge about +y with the mass at -z: torque about y turns the mass towards +x,
    gravity torque -m g l sin(θ).
    """
    prob = Problem("hinge")
    th = prob.state("th", 1, initial=0.0)
    om = prob.state("om", 1, initial=0.0)
    u = prob.control("u", 1, lb=-5, ub=5)
    ph = prob.phase("move", N=N, duration=T)
    ph.ode(th, om)
    ph.dae(M * L**2 * prob.der(om) + B * om + M * G * L * ca.sin(th) - u)
    ph.running_cost(u**2)
    prob.final_state(th, target)
    prob.final_state(om, 0.0)
    solver = Solver(prob)
    plan = solver.solve()
    assert plan.success
    return solver, plan


def test_tvlqr_tracking_in_mujoco_ends_at_the_plans_final_state_and_beats_feed_forward():
    mj = mujoco.MjModel.from_xml_string(HINGE)
    solver, plan = _plan(N=200)
    fb = LinearFeedback(solver, plan, [100.0, 10.0], [1.0])
    tr = track(mj, fb, plan.duration)
    assert tr.x.shape == (len(tr.t), 2) and tr.t[-1] == pytest.approx(plan.duration)
    # measured: final angle 9 mm·rad off with feedback, 75 without; the final rate error
    # (0.08 vs 0.14 rad/s) is the first-order plan's own, which the last interval cannot undo
    err_fb = abs(tr.x[-1, 0] - fb.x_nom[-1, 0])
    fb.K = [np.zeros_like(k) for k in fb.K]  # the same run without feedback
    err_ff = abs(track(mj, fb, plan.duration).x[-1, 0] - fb.x_nom[-1, 0])
    assert err_fb < 0.02
    assert err_fb < 0.25 * err_ff, (err_fb, err_ff)
    np.testing.assert_allclose(tr.x_ref[0], fb.x_nom[0])
    assert np.all(np.abs(tr.u) <= 5.0 + 1e-12)


def test_watched_geoms_report_mujocos_contact_normal_force():
    box_mass = 2.0
    xml = f"""
    <mujoco>
      <option timestep="0.002" gravity="0 0 -{G}"/>
      <worldbody>
        <geom name="floor" type="plane" size="1 1 0.1"/>
        <body name="arm">
          <joint name="hinge" type="hinge" axis="0 1 0" damping="1"/>
          <inertial pos="0 0 0.5" mass="0.1" diaginertia="1e-3 1e-3 1e-3"/>
        </body>
        <body name="box" pos="0.5 0 0.05">
          <freejoint/>
          <geom name="box" type="box" size="0.05 0.05 0.05" mass="{box_mass}"/>
        </body>
      </worldbody>
      <actuator><motor joint="hinge"/></actuator>
    </mujoco>
    """
    mj = mujoco.MjModel.from_xml_string(xml)

    class Hold:  # a feedback stand-in: zero torque, nominal state at rest
        t_nodes = np.array([0.0, 1.0])
        x_nom = np.zeros((2, mj.nq + mj.nv))

        def control(self, t, x):
            return {"u": np.zeros(1)}

    Hold.x_nom[:, 1:8] = [0.5, 0, 0.05, 1, 0, 0, 0]  # box at rest on the floor
    tr = track(mj, Hold(), 0.5, control_dt=0.01, watch=("box",))
    np.testing.assert_allclose(tr.force["box"][-10:], box_mass * G, rtol=1e-3)


def test_a_control_step_that_is_no_multiple_of_the_time_step_is_refused():
    mj = mujoco.MjModel.from_xml_string(HINGE)
    solver, plan = _plan(N=10)
    fb = LinearFeedback(solver, plan, [1.0, 1.0], [1.0])
    with pytest.raises(SimulationError, match="no multiple"):
        track(mj, fb, plan.duration, control_dt=1.5e-3)


def test_track_plan_builds_the_feedback_and_the_report_states_the_final_error():
    mj = mujoco.MjModel.from_xml_string(HINGE)
    solver, plan = _plan(N=100)
    tr, fb = track_plan(mj, solver.problem, plan, [100.0, 10.0], [1.0])
    rep = report(tr, fb, plan, "planned torque + TVLQR")
    assert rep["plan_status"] == "solved" and rep["validated_in"] == "mujoco"
    np.testing.assert_allclose(rep["final_state"], tr.x[-1])
    x_end = [plan.x("th")[-1, 0], plan.x("om")[-1, 0]]
    assert rep["final_state_error"] == pytest.approx(np.abs(tr.x[-1] - x_end).max())
    np.testing.assert_allclose(fb.x_nom[-1], [plan.x("th")[-1, 0], plan.x("om")[-1, 0]])
