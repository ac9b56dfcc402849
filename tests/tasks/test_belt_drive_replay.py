"""MuJoCo replay of hand paths: the scripted two-hand routing, the drive checks, bad input."""

import numpy as np
import pytest

from tasks.belt_drive.model import load_model
from tasks.belt_drive.replay import replay_gripper_path
from tasks.belt_drive.routing import spread_routing_path
from tasks.belt_drive.scenarios import NOMINAL, SCENARIOS
from toolkit.errors import DataError


@pytest.fixture(scope="module")
def nominal():
    return load_model(NOMINAL)


def test_scripted_two_hand_routing_puts_the_belt_on_both_pulleys_and_it_transmits(nominal):
    ts, ps, release, grasp = spread_routing_path(nominal)
    assert grasp == (5, NOMINAL.n_vertices - 5)
    np.testing.assert_allclose(ps[0], nominal.rest_vertices[list(grasp)])
    rep = replay_gripper_path(nominal, ts, ps, release, grasp)
    assert rep.on_both_pulleys and rep.stays_on
    assert min(rep.wrap_angle_deg) >= 120.0
    assert rep.transmission_ratio > 0
    assert abs(rep.transmission_ratio / (NOMINAL.r1 / NOMINAL.r2) - 1) <= 0.10
    assert rep.max_length_stretch <= 0.05
    assert rep.success


@pytest.mark.slow
@pytest.mark.parametrize("name", ["near", "far"])
def test_scripted_routing_works_with_pulley_two_moved_two_centimetres(name):
    model = load_model(SCENARIOS[name])
    ts, ps, release, grasp = spread_routing_path(model)
    rep = replay_gripper_path(model, ts, ps, release, grasp)
    assert rep.success, rep


def test_too_far_layout_is_reported_out_of_reach_by_the_replay():
    model = load_model(SCENARIOS["too_far"])
    ts, ps, release, grasp = spread_routing_path(model)
    rep = replay_gripper_path(model, ts, ps, release, grasp, revolutions=0.25)
    assert not rep.success
    assert rep.max_length_stretch > 0.05
    assert any("more belt" in n for n in rep.notes)


def test_bad_paths_raise_data_errors(nominal):
    ts = np.array([0.0, 1.0])
    with pytest.raises(DataError, match="starts"):
        replay_gripper_path(nominal, ts, np.zeros((2, 3)) + 1.0, 0.5)
    with pytest.raises(DataError, match="increase"):
        replay_gripper_path(nominal, ts[::-1], np.zeros((2, 3)), 0.5)
    with pytest.raises(DataError, match="release_time"):
        replay_gripper_path(nominal, ts, np.zeros((2, 3)), 2.0)
    with pytest.raises(DataError, match="hand paths"):
        replay_gripper_path(nominal, ts, np.zeros((2, 2, 3)), 0.5, (0,))
    with pytest.raises(DataError, match="record_dt"):
        start = nominal.rest_vertices[[0]][None].repeat(2, axis=0)
        replay_gripper_path(nominal, ts, start, 0.5, (0,), record_dt=0.0)
