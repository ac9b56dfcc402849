"""The belt model: numbers read from the compiled scene, the keypoint belt from a stretch test."""

import mujoco
import numpy as np
import pytest

from tasks.belt_drive.model import load_model
from tasks.belt_drive.scenarios import NOMINAL, SCENARIOS
from tasks.belt_drive.scene import compile_scene
from toolkit.errors import ProblemError


@pytest.fixture(scope="module")
def nominal():
    return load_model(NOMINAL)


def _ray(model, data, start, direction) -> float:
    gid = np.zeros(1, np.int32)
    return mujoco.mj_ray(model, data, np.array(start), np.array(direction), None, 1, -1, gid)


def test_pulley_sizes_match_where_rays_hit_the_compiled_pulleys(nominal):
    """Rays in MuJoCo find each pulley's rim and flange top where the model says they are."""
    mj = compile_scene(NOMINAL)
    data = mujoco.MjData(mj)
    mujoco.mj_forward(mj, data)
    for pul in nominal.pulleys:
        x, y = pul.center
        z_core = nominal.table_z + 0.5 * pul.core_top
        z_flange = nominal.table_z + pul.flange_mid
        assert _ray(mj, data, [x, y + 0.3, z_core], [0, -1, 0]) == pytest.approx(0.3 - pul.radius)
        hit = _ray(mj, data, [x, y + 0.3, z_flange], [0, -1, 0])
        assert hit == pytest.approx(0.3 - pul.flange_radius)
        top = _ray(mj, data, [x, y + 0.5 * pul.flange_radius, 0.3], [0, 0, -1])
        assert top == pytest.approx(0.3 - nominal.table_z - pul.flange_top)
    assert nominal.expected_ratio == pytest.approx(NOMINAL.r1 / NOMINAL.r2)
    assert nominal.center_distance == pytest.approx(NOMINAL.x2)
    hand = mj.body("hand").id
    gid = np.zeros(1, np.int32)
    start = data.xpos[hand] + [0, 0, 0.1]
    d = mujoco.mj_ray(mj, data, start, np.array([0.0, 0, -1]), None, 0, -1, gid)
    assert mj.geom(gid[0]).name == "hand" and d == pytest.approx(0.1 - nominal.hand_radius)


def test_resting_belt_weighs_on_the_table_what_its_mass_and_gravity_say(nominal):
    """Sum of the table's contact forces on the settled belt = belt mass x gravity."""
    mj = compile_scene(NOMINAL)
    data = mujoco.MjData(mj)
    for _ in range(500):
        mujoco.mj_step(mj, data)
    table = mj.geom("table").id
    force, f6 = 0.0, np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        if table in (con.geom1, con.geom2):
            mujoco.mj_contactForce(mj, data, i, f6)
            force += f6[0]
    assert force == pytest.approx(nominal.belt_mass * nominal.gravity, rel=0.02)
    assert nominal.belt_mass == pytest.approx(NOMINAL.belt_mass)
    assert nominal.vertex_radius == NOMINAL.vertex_radius
    rest = data.flexvert_xpos[:, 2] - nominal.table_z
    np.testing.assert_allclose(rest, nominal.vertex_radius, atol=5e-4)


def _pulled_length(force: float) -> float:
    """Steady belt length [m] when pulled apart by ``force`` [N] at two opposite vertices."""
    mj = compile_scene(NOMINAL)
    mj.opt.gravity[:] = 0.0
    data = mujoco.MjData(mj)
    ends = mj.body("belt_0").id, mj.body(f"belt_{NOMINAL.n_vertices // 2}").id
    lengths = []
    for step in range(2500):
        data.xfrc_applied[ends[0], 0] = force
        data.xfrc_applied[ends[1], 0] = -force
        data.qvel[:] *= 0.97
        mujoco.mj_step(mj, data)
        if step >= 2300:
            v = data.flexvert_xpos
            lengths.append(np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).sum())
    return float(np.mean(lengths))


def test_keypoint_springs_predict_the_stretch_of_a_belt_pulled_in_mujoco(nominal):
    """At a pull not used by the fit, K springs of stiffness k carrying F/2 give the length."""
    kp = nominal.keypoints
    force = 2.5  # [N] each end; each strand carries half
    predicted = kp.n_keypoints * (kp.rest_length + 0.5 * force / kp.stiffness)
    measured = _pulled_length(force)
    assert measured == pytest.approx(predicted, abs=1e-4)  # the stretch is 2.6 mm
    assert kp.belt_length == pytest.approx(nominal.belt_length, rel=0.01)
    assert measured - kp.belt_length > 1e-4  # the pull really stretched the belt
    assert kp.fit_rms_strain < 1e-3 and kp.damping > 0


def test_every_scenario_loads_with_its_own_pulley_two(nominal):
    far = load_model(SCENARIOS["far"])
    assert far.pulleys[1].center[0] == pytest.approx(nominal.pulleys[1].center[0] + 0.02)
    assert far.keypoints.belt_length == pytest.approx(nominal.keypoints.belt_length, rel=1e-3)


def test_load_model_refuses_what_is_not_a_belt_scenario():
    with pytest.raises(ProblemError, match="Scenario"):
        load_model("nominal")
