"""toolkit.sim.rollout on a tiny inline MJCF: timing of control/record calls, physics, errors."""

import mujoco
import numpy as np
import pytest

from toolkit.errors import SimulationError
from toolkit.sim.rollout import run, steps_per

SLIDE = """
<mujoco>
  <option timestep="0.001" gravity="0 0 0"/>
  <worldbody>
    <body name="cart">
      <joint name="x" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.05 0.05 0.05" mass="2"/>
    </body>
  </worldbody>
  <actuator><motor name="f" joint="x"/></actuator>
</mujoco>
"""


def _model():
    m = mujoco.MjModel.from_xml_string(SLIDE)
    return m, mujoco.MjData(m)


def test_controller_is_called_every_control_period_and_rows_cover_start_and_end():
    m, d = _model()
    calls, elapsed = [], []

    def control():
        calls.append(d.time)
        return 0.0

    def apply(cmd, dt):
        elapsed.append(dt)
        d.ctrl[0] = cmd

    rows = run(m, d, 0.5, control, apply, lambda cmd, dt: d.time, 0.05, 0.1)
    np.testing.assert_allclose(calls, np.arange(10) * 0.05, atol=1e-9)
    np.testing.assert_allclose(rows, np.arange(6) * 0.1, atol=1e-9)
    assert len(elapsed) == 500
    assert min(elapsed) == 0.0 and max(elapsed) == pytest.approx(0.049, abs=1e-9)


def test_the_final_time_is_recorded_when_it_is_no_multiple_of_the_record_period():
    m, d = _model()
    rows = run(m, d, 0.234, lambda: 0.0, lambda c, dt: None, lambda c, dt: d.time, 0.01, 0.1)
    np.testing.assert_allclose(rows, [0.0, 0.1, 0.2, 0.234], atol=1e-9)


def test_a_constant_force_command_moves_the_body_as_newton_says():
    m, d = _model()
    force, mass, T = 3.0, 2.0, 0.4

    def apply(cmd, dt):
        d.ctrl[0] = cmd

    rows = run(m, d, T, lambda: force, apply, lambda cmd, dt: float(d.qpos[0]))
    a = force / mass
    # semi-implicit Euler: x_N = a dt^2 N (N + 1) / 2
    n = steps_per(T, m.opt.timestep)
    assert rows[-1] == pytest.approx(0.5 * a * T**2, rel=0.01)
    assert rows[-1] == pytest.approx(a * m.opt.timestep**2 * n * (n + 1) / 2, rel=1e-9)


def test_bad_timing_and_a_diverging_state_raise_simulation_errors():
    m, d = _model()
    with pytest.raises(SimulationError, match="timing"):
        run(m, d, 1.0, lambda: 0.0, lambda c, t: None, control_period=1e-5)
    with pytest.raises(SimulationError, match="timing"):
        run(m, d, 0.0, lambda: 0.0, lambda c, t: None)

    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET  # keep the NaN, do not reset

    def blow_up(cmd, dt):
        d.qvel[0] = np.inf

    with pytest.raises(SimulationError, match="diverged"):
        run(m, d, 0.1, lambda: 0.0, blow_up)
