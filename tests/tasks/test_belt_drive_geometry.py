"""Pulley geometry of the planner checked against Coal."""

import casadi as ca
import numpy as np
import pytest

from tasks.belt_drive.geometry import pulley_obstacles, rounded_cylinder_gap
from tasks.belt_drive.model import load_model
from tasks.belt_drive.scenarios import NOMINAL
from tasks.belt_drive.tuning import HAND_EXPONENT, HAND_MARGIN
from toolkit.geometry.distance import query
from toolkit.geometry.shapes import sphere


@pytest.fixture(scope="module")
def nominal():
    return load_model(NOMINAL)


def test_hand_obstacles_keep_the_hand_sphere_clear_of_the_pulleys_as_coal_measures(nominal):
    """Points the smooth hand constraint accepts are >= ~HAND_MARGIN from the Coal cylinders."""
    pul = nominal.pulleys[1]
    x = ca.SX.sym("x", 3)
    infl = nominal.hand_radius + HAND_MARGIN
    a, c = pul.flange_radius + infl, pul.flange_top + infl
    gap = ca.Function(
        "g", [x], [rounded_cylinder_gap(x, pul.center, a, c, nominal.table_z, n=HAND_EXPONENT)]
    )
    obs = [o for o in pulley_obstacles(nominal) if o.name.startswith("pulley2")]
    rng = np.random.default_rng(0)
    pts = np.c_[pul.center[0] + rng.uniform(-0.08, 0.08, (4000, 2)), rng.uniform(0.0, 0.08, 4000)]
    pts[:, 1] -= pul.center[0]
    hand = sphere(nominal.hand_radius)
    accepted, clear = [], []
    for p in pts:
        if float(gap(p)) >= 0.0:
            d = min(
                query(hand, p, np.eye(3), o.shape, o.position, o.rotation).distance for o in obs
            )
            accepted.append(p)
            clear.append(d)
    assert len(accepted) > 1000
    assert min(clear) >= HAND_MARGIN - 1e-4


def test_pulley_obstacles_are_where_the_scene_puts_the_pulley_geoms(nominal):
    """Coal cylinders at the compiled geoms' world poses, with MuJoCo's sizes."""
    import mujoco

    mj = nominal.compile()
    data = mujoco.MjData(mj)
    mujoco.mj_forward(mj, data)
    for o in pulley_obstacles(nominal):
        g = mj.geom(o.name)
        np.testing.assert_allclose(o.position, data.geom_xpos[g.id], atol=1e-12)
        assert o.shape.radius == pytest.approx(g.size[0])
        assert o.shape.halfLength == pytest.approx(g.size[1])
