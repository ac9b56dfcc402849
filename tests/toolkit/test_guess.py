"""Initial points: declared guesses, dicts of trajectories over phases, plans of other grids."""

import numpy as np
import pytest

from toolkit.errors import ProblemError
from toolkit.guess import guess_from_dict
from toolkit.problem import Problem
from toolkit.solve import Solver, solve


def test_nan_in_a_guess_dict_is_refused(di):
    with pytest.raises(ProblemError, match="NaN"):
        solve(di(), guess={"x": np.full((41, 1), np.nan)})


def test_the_default_guess_goes_linearly_from_the_initial_to_the_final_state(di):
    solver = Solver(di(N=10))
    w = solver.tr.default_guess()
    np.testing.assert_allclose(solver.tr.layout.get(w, "x")[:, 0], np.linspace(0, 1, 11))
    np.testing.assert_allclose(solver.tr.layout.get(w, "u"), 0.0)


def test_a_trajectory_guess_is_spread_over_all_phases_by_grid_index():
    prob = Problem("two")
    x = prob.state("x", 1, initial=0.0)
    for name, n in (("a", 4), ("b", 6)):
        prob.phase(name, N=n, duration=1.0).ode(x, 1.0)
    solver = Solver(prob)
    ramp = np.linspace(0.0, 10.0, 3)[:, None]  # 3 samples spread over the 10 intervals
    w = guess_from_dict(solver.tr, {"x": ramp, "durations": {"b": 2.0}})
    np.testing.assert_allclose(solver.tr.layout.get(w, "x")[:, 0], np.arange(11.0))
    assert solver.tr.durations(w) == {"a": 1.0, "b": 1.0}  # fixed durations stay fixed


def test_a_plan_of_another_grid_warm_starts_by_resampling(di):
    coarse = solve(di(N=10))
    fine = Solver(di(N=40))
    cold = fine.solve()
    warm = fine.solve(guess=coarse)
    assert warm.success and warm.stats["iterations"] < cold.stats["iterations"]
    np.testing.assert_allclose(warm.x("x"), cold.x("x"), atol=1e-6)


def test_a_guess_vector_of_the_wrong_size_is_refused(di):
    with pytest.raises(ProblemError, match="guess vector"):
        solve(di(N=5), guess=np.zeros(3))
