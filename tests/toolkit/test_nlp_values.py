"""Numeric NLP data: bounds with the initial state fixed, the parameter vector, durations."""

import casadi as ca
import numpy as np
import pytest

from toolkit.errors import ProblemError
from toolkit.problem import Problem
from toolkit.transcription import Transcription


@pytest.fixture()
def tracking():
    prob = Problem("track")
    x = prob.state("x", 2, lb=-5.0, ub=5.0, initial=[1.0, np.nan])
    u = prob.control("u", 1, lb=-1.0, ub=1.0)
    ref = prob.signal("ref", 1)
    H = prob.constant("H", 1, value=2.0)
    prob.constant("goal", 2, value=[0.5, 0.25])
    ph = prob.phase("run", N=4, duration=H)
    ph.ode(x, ca.vertcat(u, x[0]))
    ph.running_cost((x[0] - ref) ** 2)
    return Transcription(prob)


def test_bounds_fix_the_given_initial_entries_and_leave_nan_entries_free(tracking):
    lbx, ubx = tracking.bounds()
    lay = tracking.layout
    lo, hi = lay.get(lbx, "x", "run"), lay.get(ubx, "x", "run")
    assert lo[0, 0] == hi[0, 0] == 1.0
    assert (lo[0, 1], hi[0, 1]) == (-5.0, 5.0)
    np.testing.assert_array_equal(lo[1:], -5.0)
    lbx, ubx = tracking.bounds({"x": [0.0, 2.0]})
    np.testing.assert_array_equal(lay.get(lbx, "x", "run")[0], [0.0, 2.0])
    with pytest.raises(ProblemError, match="unknown states"):
        tracking.bounds({"y": 1.0})


def test_the_parameter_vector_holds_constants_then_signals_node_by_node(tracking):
    ref = np.arange(5.0)
    pv = tracking.parameters({"goal": [3.0, 4.0]}, {"ref": ref}, penalty=7.0)
    np.testing.assert_array_equal(pv[:3], [2.0, 3.0, 4.0])  # H, goal
    np.testing.assert_array_equal(pv[tracking.sig_slices["run"]], ref)
    assert pv[tracking.p_index["penalty"]] == 7.0 and pv.size == 3 + 5 + 1
    assert tracking.durations(
        tracking.default_guess(), tracking.parameters({"H": 3.0}, {"ref": ref})
    ) == {"run": 3.0}


@pytest.mark.parametrize(
    "constants, signals, words",
    [
        ({}, {}, "no values given for signals"),
        ({"nope": 1.0}, {"ref": np.zeros(5)}, "unknown constants"),
        ({"goal": [1.0, np.nan]}, {"ref": np.zeros(5)}, "finite"),
        ({}, {"ref": np.zeros(4)}, r"expected shape \(5, 1\)"),
        ({}, {"ref": np.zeros(5), "other": 1}, "unknown signals"),
    ],
)
def test_bad_constants_and_signals_are_refused(tracking, constants, signals, words):
    with pytest.raises(ProblemError, match=words):
        tracking.parameters(constants, signals)
