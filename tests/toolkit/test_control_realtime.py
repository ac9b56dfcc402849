"""Settings of the real-time re-plan path and how a RecedingHorizon picks its Solver."""

import pytest

from toolkit.control.realtime import REPLAN_SOLVERS, RealTime
from toolkit.control.replanning import Replanning
from toolkit.errors import ProblemError


def test_replanning_takes_the_known_re_plan_solvers_and_refuses_others():
    assert Replanning().replan_solver == "ipopt"
    for name in REPLAN_SOLVERS:
        assert Replanning(replan_solver=name).replan_solver == name
    with pytest.raises(ProblemError, match="replan_solver"):
        Replanning(replan_solver="qp")
    with pytest.raises(ProblemError, match="RealTime"):
        Replanning(realtime={"realtime_iterations": 5})


@pytest.mark.parametrize(
    "bad",
    [
        {"realtime_iterations": 0},
        {"realtime_iterations": 2.5},
        {"realtime_tol": 0.0},
        {"realtime_mu_init": float("nan")},
    ],
)
def test_real_time_settings_refuse_values_that_make_no_sense(bad):
    with pytest.raises(ProblemError, match=next(iter(bad))):
        RealTime(**bad)


def test_real_time_settings_become_fatrops_options():
    opts = RealTime(realtime_iterations=12, realtime_tol=1e-6).fatrop()
    assert opts["max_iter"] == 12 and opts["tol"] == 1e-6 and opts["print_level"] == 0


def test_the_mode_tolerance_must_be_positive():
    with pytest.raises(ProblemError, match="realtime_mode_tol"):
        RealTime(realtime_mode_tol=-1.0)
