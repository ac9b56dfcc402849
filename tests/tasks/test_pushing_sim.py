"""Pushing in MuJoCo: the quasi-static model against MuJoCo, the pusher pair, calibration."""

import numpy as np
import pytest

from tasks.pushing.calibration import calibrate
from tasks.pushing.model import PushingScene
from tasks.pushing.quasi_static import simulate_quasi_static
from tasks.pushing.sim import PusherCommand, PushingSim
from toolkit.errors import DataError, SimulationError


def _stroke(scene, offset, angle_deg, duration=3.0, **kw):
    par = scene.params
    sim = PushingSim(scene, **kw)
    start = np.array([-par.half_x - par.pusher_radius, offset])
    vel = 0.05 * np.array([np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))])
    sim.reset(np.zeros(3), start)
    return sim.rollout(lambda st: PusherCommand(start + vel * st.t, vel), duration)


def test_quasi_static_model_matches_mujoco_on_rotating_pushes():
    scene = PushingScene()
    par = scene.params
    for off, ang in ((0.02, 25.0), (-0.03, -30.0)):
        ro = _stroke(scene, off, ang)
        qs, _ = simulate_quasi_static(
            ro.pusher_xy, ro.slider_pose[0], par.half_x, par.half_y, par.c, par.mu_pusher,
            par.pusher_radius,
        )  # fmt: skip
        assert abs(ro.slider_pose[-1, 2]) > 0.5  # the push really turns the slider
        assert np.linalg.norm(qs[-1, :2] - ro.slider_pose[-1, :2]) < 0.005
        assert abs(qs[-1, 2] - ro.slider_pose[-1, 2]) < np.radians(3)


def test_a_central_push_moves_the_slider_with_the_pusher_and_records_contact():
    scene = PushingScene()
    ro = _stroke(scene, 0.0, 0.0, duration=1.0)
    moved = ro.slider_pose[-1, 0] - ro.slider_pose[0, 0]
    assert moved == pytest.approx(ro.pusher_xy[-1, 0] - ro.pusher_xy[0, 0], abs=2e-3)
    assert ro.in_contact[10:].all() and np.all(ro.normal_force[10:] > 0)
    assert np.all(np.isinf(ro.obstacle_distance))


def test_vertical_friction_at_the_pusher_is_removed_by_the_anisotropic_pair():
    scene = PushingScene()
    plain = _stroke(scene, 0.0, 0.0, duration=1.0, frictionless_vertical=False)
    fixed = _stroke(scene, 0.0, 0.0, duration=1.0)
    assert plain.vertical_friction_ratio.max() > 0.1
    assert fixed.vertical_friction_ratio.max() < 1e-3
    assert fixed.in_contact[10:].all()


def test_a_bad_controller_command_is_a_simulation_error():
    sim = PushingSim(PushingScene())
    sim.reset(np.zeros(3), np.array([-0.1, 0.0]))
    with pytest.raises(SimulationError, match="bad command"):
        sim.rollout(lambda st: PusherCommand(np.array([np.nan, 0.0]), np.zeros(2)), 0.1)
    with pytest.raises(DataError):
        simulate_quasi_static(np.zeros((5, 3)), np.zeros(3), 0.045, 0.045, 0.03, 0.3, 0.01)


def test_calibration_recovers_known_c_and_mu_within_ten_percent():
    scene = PushingScene(mu_pusher=0.5, support_grid=4, support_extent=0.6)
    cal = calibrate(scene, x0=(0.04, 0.25))
    assert cal.c == pytest.approx(scene.params.c, rel=0.10)
    assert cal.mu_pusher == pytest.approx(0.5, rel=0.10)
    assert cal.rms_after_m <= cal.rms_before_m
