"""Reach plans in both formulations: dynamics, goal, torque limits, clearance in MuJoCo and Coal."""

import dataclasses

import mujoco
import numpy as np
import pytest

from tasks.reach import SCENARIOS, load_model, plan
from tasks.reach.model import LINKS, ee_positions
from tasks.reach.validate import audit

SCENARIO = SCENARIOS["two_boxes"]


@pytest.fixture(scope="module")
def model():
    return load_model(SCENARIO)


@pytest.fixture(scope="module")
def sd_plan(model):
    return plan(SCENARIO, model)


@pytest.fixture(scope="module")
def poly_plan(model):
    return plan(dataclasses.replace(SCENARIO, formulation="polytope"), model)


def _mujoco_clearances(model, qs):
    """MuJoCo geom distances (nodes, links, obstacles) [m] at the planned configurations."""
    m = model.mj_model
    d, ft = mujoco.MjData(m), np.zeros(6)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in LINKS]
    obs = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, ob.name) for ob in SCENARIO.obstacles]
    out = np.zeros((len(qs), len(ids), len(obs)))
    for k, q in enumerate(qs):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        for i, g1 in enumerate(ids):
            for j, g2 in enumerate(obs):
                out[k, i, j] = mujoco.mj_geomDistance(m, d, g1, g2, 10.0, ft)
    return out


def _check_plan(model, p):
    assert p.success, p.summary()
    assert p.stats["max_dynamics_defect"] <= 1e-6
    ee = ee_positions(model.mj_model, p.x("q")[-1:])[0]
    np.testing.assert_allclose(ee[:2], SCENARIO.goal, atol=1e-6)
    np.testing.assert_allclose(p.x("v")[-1], 0.0, atol=1e-8)
    assert np.abs(p.u("tau")).max() <= model.tau_max.max() + 1e-6
    clear = _mujoco_clearances(model, p.x("q")[1:])
    assert clear.min() >= SCENARIO.margin - 1e-6
    # both obstacles shape the motion: each has an active link at the margin
    np.testing.assert_allclose(clear.min(axis=(0, 1)), SCENARIO.margin, atol=1e-5)
    a = audit(p, model)  # Coal, between the nodes too
    assert a.ok and a.min_distance >= 0.0
    assert len(a.pairs) == len(LINKS) * len(SCENARIO.obstacles)


def test_signed_distance_reach_solves_and_clears_both_boxes_at_the_margin(model, sd_plan):
    assert sd_plan.stats["homotopy_steps"] == 0
    assert sd_plan.stats["total_solve_time_s"] == sd_plan.stats["solve_time_s"]
    _check_plan(model, sd_plan)


def test_polytope_reach_solves_with_complementarity_from_the_signed_distance_plan(
    model, sd_plan, poly_plan
):
    st = poly_plan.stats
    assert st["max_complementarity_residual"] <= 1e-6
    assert st["n_pairs"] == 6 * len(model.pairs(SCENARIO.margin)) * SCENARIO.N
    assert st["warm_start_solve_time_s"] > 0
    assert st["total_solve_time_s"] == pytest.approx(
        st["solve_time_s"] + st["warm_start_solve_time_s"]
    )
    _check_plan(model, poly_plan)
    # the same optimum: the two formulations state the same constraint
    assert st["objective"] == pytest.approx(sd_plan.stats["objective"], rel=1e-3)
