"""toolkit.sim.contacts on a tiny inline MJCF: contact lookup, forces against m g, distances."""

import mujoco
import numpy as np
import pytest

from toolkit.sim.contacts import contact_force, contact_index, min_distance, world_force

BALLS = """
<mujoco>
  <option timestep="0.001"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="ball" pos="0 0 0.05">
      <freejoint/>
      <geom name="ball" type="sphere" size="0.05" mass="0.5"/>
    </body>
    <geom name="post_a" type="sphere" size="0.02" pos="0.3 0 0.5" contype="0" conaffinity="0"/>
    <geom name="post_b" type="sphere" size="0.03" pos="0 0.4 0.5" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def resting():
    m = mujoco.MjModel.from_xml_string(BALLS)
    d = mujoco.MjData(m)
    for _ in range(1500):  # settle on the floor
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    ids = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in
           ("floor", "ball", "post_a", "post_b")}  # fmt: skip
    return m, d, ids


def test_the_resting_contact_is_found_in_either_order_and_carries_the_weight(resting):
    m, d, g = resting
    i = contact_index(d, g["ball"], g["floor"])
    assert i >= 0 and i == contact_index(d, g["floor"], g["ball"])
    assert contact_index(d, g["ball"], g["post_a"]) == -1
    f = contact_force(m, d, i)
    weight = 0.5 * np.linalg.norm(m.opt.gravity)
    assert f[0] == pytest.approx(weight, rel=1e-3)
    on_ball = world_force(d, i, f, g["floor"])
    on_floor = world_force(d, i, f, g["ball"])
    np.testing.assert_allclose(on_ball, [0.0, 0.0, weight], atol=1e-3 * weight)
    np.testing.assert_allclose(on_floor, -on_ball)
    assert not contact_force(m, d, -1).any()


def test_min_distance_is_the_gap_between_sphere_surfaces(resting):
    m, d, g = resting
    centre = d.geom_xpos[g["ball"]]
    gaps = [
        np.linalg.norm(centre - np.array([0.3, 0.0, 0.5])) - 0.07,
        np.linalg.norm(centre - np.array([0.0, 0.4, 0.5])) - 0.08,
    ]
    got = min_distance(m, d, g["ball"], [g["post_a"], g["post_b"]])
    assert got == pytest.approx(min(gaps), abs=1e-6)
    assert min_distance(m, d, g["ball"], [g["post_a"]], distmax=0.1) == pytest.approx(0.1)
    assert min_distance(m, d, g["ball"], []) == np.inf
