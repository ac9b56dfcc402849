"""Torque replay in MuJoCo: checked on an inline 2-link arm against plain MuJoCo and Coal."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from toolkit.errors import SimulationError
from toolkit.geometry.distance import query
from toolkit.geometry.shapes import box, capsule
from toolkit.sim.torque_replay import replay_torques

# hinges about y, links hanging along -z (gravity acts on the joints); the timestep 2^-9 s is
# exact in binary, so node times k * n * dt coincide with step times
ARM = """
<mujoco>
  <option timestep="0.001953125" integrator="{integrator}"/>
  <worldbody>
    <geom name="wall" type="box" pos="0.3 0.1 -0.5" size="0.05 0.05 0.05"/>
    <body name="upper"><joint name="shoulder" axis="0 1 0"/>
      <geom name="upper" type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03" mass="1"
            contype="1" conaffinity="0"/>
      <body name="lower" pos="0 0 -0.3"><joint name="elbow" axis="0 1 0"/>
        <geom name="lower" type="capsule" fromto="0 0 0 0 0 -0.25" size="0.025" mass="0.6"
              contype="1" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="shoulder" gear="2" ctrlrange="-10 10"/>
    <motor joint="elbow" ctrlrange="-5 5"/>
  </actuator>
</mujoco>"""
GEAR = np.array([2.0, 1.0])


def _arm(integrator: str = "Euler") -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(ARM.format(integrator=integrator))


def _plain_rollout(m, q0, U, n_sub):
    """Nodes (K+1) of a plain mj_step loop holding each torque U[k] for n_sub steps."""
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    Q, V = [d.qpos.copy()], [d.qvel.copy()]
    for u in U:
        for _ in range(n_sub):
            d.ctrl[:] = u / GEAR
            mujoco.mj_step(m, d)
        Q.append(d.qpos.copy())
        V.append(d.qvel.copy())
    return np.array(Q), np.array(V)


def test_held_torques_without_feedback_reproduce_a_plain_mujoco_rollout():
    m = _arm()
    n_sub, K = 8, 40
    U = np.random.default_rng(0).uniform(-3, 3, (K, 2))
    Q, V = _plain_rollout(m, [0.3, -0.2], U, n_sub)
    t = np.arange(K + 1) * n_sub * m.opt.timestep
    ro = replay_torques(m, t, Q, V, U, kp=0.0, kd=0.0)
    assert ro.qpos.shape == (K * n_sub + 1, 2)
    np.testing.assert_allclose(ro.qpos[::n_sub], Q, atol=1e-12)
    np.testing.assert_allclose(ro.qvel[::n_sub], V, atol=1e-12)
    np.testing.assert_allclose(ro.tau[:-1], np.repeat(U, n_sub, axis=0), atol=1e-12)
    assert ro.clipped_steps == 0


@pytest.mark.parametrize("integrator", ["Euler", "implicitfast"])
def test_mj_inverse_torques_replayed_step_by_step_reproduce_the_trajectory(integrator):
    m = _arm(integrator)
    m.dof_damping[:] = 0.1  # damping, which both integrators treat implicitly
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_INVDISCRETE  # invert the discrete step
    d = mujoco.MjData(m)
    dt, steps = m.opt.timestep, 400
    ts = np.arange(steps + 2) * dt
    q = np.column_stack([0.4 * np.sin(3 * ts), -0.6 * np.sin(2 * ts + 0.5)])
    v = np.vstack([[0.0, 0.0], np.diff(q, axis=0) / dt])  # q[k+1] = q[k] + dt v[k+1]
    v[0] = v[1]
    a = np.diff(v, axis=0) / dt
    tau = np.zeros((steps, 2))
    for k in range(steps):
        d.qpos[:], d.qvel[:], d.qacc[:] = q[k], v[k], a[k]
        mujoco.mj_inverse(m, d)
        tau[k] = d.qfrc_inverse
    n = steps + 1
    ro = replay_torques(m, ts[:n], q[:n], v[:n], tau, kp=0.0, kd=0.0)
    np.testing.assert_allclose(ro.qpos, q[:n], atol=1e-9)
    assert np.abs(tau).max() > 0.5  # gravity and motion need real torques [N m]


def test_pd_error_after_a_reference_step_decays_like_a_critically_damped_oscillator():
    m = _arm()
    m.opt.gravity[:] = 0.0  # no load: the M-scaled PD alone sets the error dynamics
    dt, N = m.opt.timestep, 200
    t = np.arange(N + 1) * 2 * dt
    q0, delta = np.array([0.3, -0.5]), np.array([0.05, -0.04])
    Q = np.tile(q0 + delta, (N + 1, 1))
    Q[0] = q0
    ro = replay_torques(m, t, Q, np.zeros((N + 1, 2)), np.zeros((N, 2)), kp=900.0, kd=60.0,
                        settle=0.5)  # fmt: skip
    err = (q0 + delta) - ro.qpos
    w = 30.0  # sqrt(kp), zeta = kd / (2 w) = 1
    closed_form = delta * ((1 + w * ro.t) * np.exp(-w * ro.t))[:, None]
    assert np.all(np.abs(err - closed_form).max(axis=0) < 0.05 * np.abs(delta))
    assert np.all(np.abs(err[-1]) < 1e-9 * np.abs(delta))
    assert ro.t[-1] == pytest.approx(t[-1] + 0.5)


def test_watched_distances_equal_coal_distances_of_the_replayed_states():
    m = _arm()
    K, n_sub = 20, 5
    U = np.tile([0.0, 2.0], (K, 1))
    Q, V = _plain_rollout(m, [0.0, 0.0], U, n_sub)
    t = np.arange(K + 1) * n_sub * m.opt.timestep
    ro = replay_torques(m, t, Q, V, U, watch=[("lower", "wall")])
    wall = box([0.1, 0.1, 0.1])
    lower = capsule(0.025, 0.25)
    d0 = ro.pair_distance["lower|wall"][0]
    for s in range(0, len(ro.t), 7):
        a1, a2 = ro.qpos[s]
        elbow = np.array([-0.3 * np.sin(a1), 0.0, -0.3 * np.cos(a1)])
        c, sn = np.cos(a1 + a2), np.sin(a1 + a2)
        R = np.array([[c, 0.0, sn], [0.0, 1.0, 0.0], [-sn, 0.0, c]])  # rotation about y
        centre = elbow + R @ [0.0, 0.0, -0.125]
        ref = query(lower, centre, R, wall, np.array([0.3, 0.1, -0.5]), np.eye(3)).distance
        assert ro.pair_distance["lower|wall"][s] == pytest.approx(ref, abs=1e-9)
    assert ro.contacts == 0 and 0.1 < ro.min_distance < d0


def test_contact_steps_are_the_steps_where_the_watched_pair_penetrates():
    post = '<geom name="post" type="box" pos="0.2 0 -0.45" size="0.03 0.03 0.03"/>\n'
    xml = ARM.format(integrator="Euler").replace("  <worldbody>\n", "  <worldbody>\n" + post)
    m = mujoco.MjModel.from_xml_string(xml)
    K, n_sub = 40, 5
    U = np.tile([0.0, 1.5], (K, 1))  # swings the lower link into the post
    Q, V = _plain_rollout(m, [0.0, 0.0], U, n_sub)
    t = np.arange(K + 1) * n_sub * m.opt.timestep
    ro = replay_torques(m, t, Q, V, U, kp=0.0, kd=0.0, watch=[("lower", "post")])
    dist = ro.pair_distance["lower|post"]
    assert ro.contacts > 0 and ro.max_penetration > 0
    assert ro.contacts == int(np.sum(dist < 0))


def test_torques_beyond_the_control_range_are_clipped_and_counted():
    m = _arm()
    K = 10
    t = np.arange(K + 1) * 4 * m.opt.timestep
    U = np.tile([50.0, -50.0], (K, 1))
    ro = replay_torques(m, t, np.zeros((K + 1, 2)), np.zeros((K + 1, 2)), U, kp=0.0, kd=0.0)
    np.testing.assert_allclose(ro.tau[:-1], np.tile([20.0, -5.0], (len(ro.t) - 1, 1)))
    assert ro.clipped_steps == len(ro.t) - 1


def test_bad_plans_models_and_pairs_raise_simulation_errors_that_name_them():
    m = _arm()
    t, z = np.array([0.0, 0.1]), np.zeros((2, 2))
    with pytest.raises(SimulationError, match="shapes"):
        replay_torques(m, t, z, z, np.zeros((2, 2)))
    with pytest.raises(SimulationError, match="increasing"):
        replay_torques(m, np.array([0.1, 0.0]), z, z, np.zeros((1, 2)))
    with pytest.raises(SimulationError, match="nowhere"):
        replay_torques(m, t, z, z, np.zeros((1, 2)), watch=[("lower", "nowhere")])
    with pytest.raises(SimulationError, match="RK4"):
        replay_torques(_arm("RK4"), t, z, z, np.zeros((1, 2)))
    xml = ARM.format(integrator="Euler")
    servo = xml.replace('<motor joint="elbow" ctrlrange="-5 5"/>', '<position joint="elbow"/>')
    with pytest.raises(SimulationError, match="plain motors"):
        replay_torques(mujoco.MjModel.from_xml_string(servo), t, z, z, np.zeros((1, 2)))
