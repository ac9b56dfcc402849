import warnings

import mujoco
import numpy as np
import pytest

from toolkit.belt_scene import LAYOUTS, NOMINAL, get_layout, scene_xml
from toolkit.errors import DataError, InfeasibleError, ProblemError
from toolkit.sim.belt import replay_gripper_path, spread_routing_path
from toolkit.sim.belt_identify import stretch_test


def test_scene_file_is_the_generated_nominal_scene_and_steps_without_warnings():
    with open("models/belt_drive/scene.xml") as fh:
        assert fh.read() == scene_xml(NOMINAL)
    model = mujoco.MjModel.from_xml_path("models/belt_drive/scene.xml")
    data = mujoco.MjData(model)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(500):
            mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))
    assert all(w.lastinfo == 0 and w.number == 0 for w in data.warning)
    assert model.flex_vertnum[0] == NOMINAL.n_vertices


def test_stretch_test_recovers_the_belt_length_and_a_linear_stiffness():
    par = stretch_test(NOMINAL, n_keypoints=8)
    assert par.belt_length == pytest.approx(NOMINAL.belt_length, rel=0.01)
    assert par.fit_rms_strain < 1e-3
    assert par.stiffness == pytest.approx(par.axial_stiffness / par.rest_length)
    assert par.mass == pytest.approx(NOMINAL.belt_mass / 8)
    assert par.damping > 0


def test_scripted_two_hand_routing_puts_the_belt_on_both_pulleys_and_it_transmits():
    lay = get_layout("nominal")
    ts, ps, release, grasp = spread_routing_path(lay)
    rep = replay_gripper_path(lay, ts, ps, release, grasp)
    assert rep.on_both_pulleys and rep.stays_on
    assert min(rep.wrap_angle_deg) >= 120.0
    assert rep.transmission_ratio > 0
    assert abs(rep.transmission_ratio / rep.expected_ratio - 1) <= 0.10
    assert rep.max_length_stretch <= 0.05
    assert rep.success


@pytest.mark.slow
@pytest.mark.parametrize("name", ["near", "far"])
def test_scripted_routing_works_with_pulley_two_moved_two_centimetres(name):
    lay = get_layout(name)
    ts, ps, release, grasp = spread_routing_path(lay)
    rep = replay_gripper_path(lay, ts, ps, release, grasp)
    assert rep.success, rep


def test_too_far_layout_is_reported_out_of_reach_by_the_replay():
    lay = get_layout("too_far")
    ts, ps, release, grasp = spread_routing_path(lay)
    rep = replay_gripper_path(lay, ts, ps, release, grasp, revolutions=0.25)
    assert not rep.success
    assert rep.max_length_stretch > 0.05


def test_too_far_layout_raises_infeasible_before_planning():
    from tasks.belt_drive import check_reach

    lay = get_layout("too_far")
    with pytest.raises(InfeasibleError, match="too far"):
        check_reach(lay, stretch_test(lay, 8))
    check_reach(NOMINAL, stretch_test(NOMINAL, 8))


def test_bad_inputs_raise_toolkit_errors():
    with pytest.raises(ProblemError):
        get_layout("nope")
    with pytest.raises(ProblemError):
        scene_xml(NOMINAL, grasp_vertices=(NOMINAL.n_vertices,))
    ts = np.array([0.0, 1.0])
    with pytest.raises(DataError):
        replay_gripper_path(NOMINAL, ts, np.zeros((2, 3)) + 1.0, 0.5)
    assert set(LAYOUTS) >= {"nominal", "near", "far", "too_far"}
