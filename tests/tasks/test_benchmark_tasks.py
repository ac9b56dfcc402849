"""Every benchmark task solves from the naive guess, to tight residuals, reaching its target."""

import numpy as np
import pytest

from tasks.benchmarks import BENCHMARK_TASKS
from tasks.cartpole import problem as cartpole
from toolkit.solve import SolveOptions, solve

TASKS = BENCHMARK_TASKS


@pytest.fixture(scope="module")
def plans():
    return {name: solve(build()) for name, build in TASKS.items()}


@pytest.mark.parametrize("name", sorted(TASKS))
def test_task_solves_with_small_defect_and_reaches_the_target(plans, name):
    plan = plans[name]
    assert plan.status == "solved", plan.summary()
    assert plan.stats["max_dynamics_defect"] <= 1e-6
    # Ipopt relaxes bounds by bound_relax_factor (1e-8 relative): allow that much
    assert plan.stats["max_bound_violation"] <= 1e-6
    if plan.stats["n_pairs"]:
        assert plan.stats["max_complementarity_residual"] <= 1e-6
        assert plan.stats["max_complementarity_product"] <= 1e-6
    state = "theta" if name.startswith("pendulum") else "q"
    final = plan.x(state)[-1]
    target = {"theta": [np.pi], "q": [0.0, np.pi]}[state]
    if name.startswith("acrobot"):
        target = [np.pi, 0.0]
    np.testing.assert_allclose(final, target, atol=1e-6)


def test_soft_wall_forces_act_only_where_the_tip_is_past_a_wall(plans):
    plan = plans["cartpole_soft_walls_light"]
    par, walls, _ = cartpole.WALL_SETS["light"]
    q = plan.x("q")[1:]
    tip = q[:, 0] + par.l * np.sin(q[:, 1])
    gap = np.column_stack([walls.d - tip, tip + walls.d])
    lam = plan.y("lam")
    assert lam.max() > 1.0, "the walls should be used in this swing-up"
    touching = lam > 1e-4
    assert np.all(gap[touching] < 0), "force without penetration"
    assert np.all(lam[gap > 1e-4] < 1e-4), "force while clear of the wall"
    np.testing.assert_allclose(lam[touching], -walls.k * gap[touching], rtol=1e-3, atol=1e-5)


def test_walled_swing_up_differs_from_the_free_one_where_the_walls_matter(plans):
    walled = plans["cartpole_soft_walls_light"]
    par, walls, dt = cartpole.WALL_SETS["light"]
    free = solve(cartpole.swing_up(N=100, dt=dt, params=par))
    assert free.success
    q = free.x("q")
    tip_free = q[:, 0] + par.l * np.sin(q[:, 1])
    assert np.abs(tip_free).max() > walls.d + 0.05, "the free swing-up goes through the walls"
    qw = walled.x("q")
    diff = np.abs(qw[:, 1] - q[:, 1]).max()
    assert diff > 0.1


def test_minimum_time_is_shorter_than_a_fixed_time_solve_and_inside_its_bounds():
    fixed = solve(cartpole.swing_up())
    mt = solve(cartpole.swing_up_min_time(t_bounds=(0.3, 10.0)))
    assert fixed.success and mt.success
    T = mt.durations["swing"]
    assert 0.3 <= T <= 10.0
    assert T < fixed.duration - 0.5
    np.testing.assert_allclose(mt.x("q")[-1], [0, np.pi], atol=1e-6)


def test_the_three_reformulations_solve_soft_walls_to_the_same_tolerance():
    for ref in ("per_pair", "per_step", "penalty"):
        plan = solve(cartpole.soft_walls("light"), SolveOptions(reformulation=ref))
        assert plan.success, (ref, plan.summary())
        assert plan.stats["max_complementarity_residual"] <= 1e-6, ref
        assert plan.stats["max_dynamics_defect"] <= 1e-6, ref
        assert plan.stats["homotopy_steps"] >= 2, ref
