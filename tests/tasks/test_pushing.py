"""The pushing package through the task contract: names, every scenario planned and validated."""

import numpy as np
import pytest

import tasks.pushing as pushing
from toolkit.task import check_task


def test_pushing_follows_the_task_contract():
    check_task(pushing)
    assert callable(pushing.validate) and callable(pushing.plan)


def test_contract_path_plans_and_validates_the_straight_push_in_mujoco():
    sc = pushing.SCENARIOS["straight"]
    model = pushing.load_model(sc)
    p = pushing.plan(sc, model)
    assert p.success, p.status
    rep = pushing.validate(p, sc, model, closed_loop=False)
    assert rep["sim"]["final_position_error_m"] < 0.005


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(pushing.SCENARIOS))
def test_every_scenario_solves_with_small_residual_and_clearance(name):
    sc = pushing.SCENARIOS[name]
    model = pushing.load_model(sc)
    p = pushing.plan(sc, model)
    assert p.success, p.status
    assert p.stats["max_complementarity_residual"] <= 1e-6
    assert np.allclose(p.x("x")[-1, :3], sc.goal, atol=1e-6)
    rep = pushing.validate(p, sc, model, open_loop=False, closed_loop=False)
    if sc.obstacles:
        assert rep["min_clearance_m"] >= 0.0
