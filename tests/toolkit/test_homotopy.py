"""The δ homotopy loop with a scripted stand-in for Ipopt: schedule, stop, backtrack, fail."""

import numpy as np
import pytest

from toolkit.complementarity import Homotopy
from toolkit.errors import SolverOptionError
from toolkit.homotopy import HomotopyRun, status_name


class ScriptedIpopt:
    """Returns "solved" unless ``fails(δ)`` for the δ passed in the parameters."""

    def __init__(self, fails=lambda delta: False, residual=lambda delta: delta):
        self.fails, self.residual_of, self.calls = fails, residual, []

    def __call__(self, **args):
        delta = float(args["p"][0])
        self.calls.append(delta)
        self._status = "Restoration_Failed" if self.fails(delta) else "Solve_Succeeded"
        return {"x": [delta], "f": 1.0, "lam_x": [0.0], "lam_g": [0.0]}

    def stats(self):
        return {"return_status": self._status, "iter_count": 2}


def run(ipopt, hom, deltas=None, pairs=True, exact=True):
    hr = HomotopyRun(
        nlpsol=lambda warm: ipopt,
        step_data=lambda delta: (np.array([delta]), np.zeros(0)),
        residual=lambda w, p: dict.fromkeys(
            ("residual", "max_abs_product", "max_min"), ipopt.residual_of(w[0])
        ),
        homotopy=hom,
        pairs=pairs,
        exact=exact,
    )
    hr.run(np.zeros(1), None, None, None, None, np.zeros(0), deltas or hom.deltas())
    return hr


def test_the_loop_stops_once_the_residual_is_below_the_tolerance():
    hr = run(ScriptedIpopt(), Homotopy(tol=1.5e-3))
    assert hr.status == "solved"
    np.testing.assert_allclose(hr.log[-1]["delta"], 1e-3)  # residual = δ is below tol there
    assert hr.iterations == 2 * len(hr.log) == 8


def test_a_relaxation_runs_its_schedule_down_to_delta_min_whatever_the_residual():
    hr = run(ScriptedIpopt(residual=lambda d: 0.0), Homotopy(delta_min=1e-4), exact=False)
    assert [e["delta"] for e in hr.log] == pytest.approx([1.0, 0.1, 0.01, 1e-3, 1e-4])
    assert hr.status == "solved"


def test_a_residual_above_tolerance_at_delta_min_extends_the_schedule_to_the_floor():
    hr = run(ScriptedIpopt(residual=lambda d: np.sqrt(d)), Homotopy(tol=1e-5))
    np.testing.assert_allclose(hr.best.delta, 1e-10)  # sqrt(δ) <= 1e-5 needs δ = 1e-10
    assert len(hr.log) == 11


def test_a_failed_step_is_retried_at_the_geometric_midpoint_of_the_last_success():
    hr = run(ScriptedIpopt(fails=lambda d: d < 0.02), Homotopy(max_backtracks=1))
    deltas = [e["delta"] for e in hr.log]
    assert deltas == pytest.approx([1.0, 0.1, 0.01, np.sqrt(0.1 * 0.01), 1e-3])
    assert hr.backtracks == 1 and hr.best.delta == pytest.approx(np.sqrt(1e-3))
    assert hr.status == "restoration_failed"  # 1e-3 failed too and no backtrack was left


def test_acceptable_steps_continue_the_homotopy_and_every_raw_status_is_logged():
    class Acceptable(ScriptedIpopt):
        def stats(self):
            return {"return_status": "Solved_To_Acceptable_Level", "iter_count": 1}

    hr = run(Acceptable(), Homotopy(tol=1.5e-3))
    assert hr.status == "acceptable" and hr.best.delta == pytest.approx(1e-3)
    assert hr.ipopt_statuses == ["Solved_To_Acceptable_Level"] * 4


def test_a_first_step_that_fails_keeps_its_iterate_and_status():
    hr = run(ScriptedIpopt(fails=lambda d: True), Homotopy())
    assert hr.status == "restoration_failed" and len(hr.log) == 1
    assert hr.best is not None and hr.best.delta == 1.0


def test_ipopt_status_names_map_to_the_toolkits():
    assert status_name("Solve_Succeeded") == "solved"
    assert status_name("Solved_To_Acceptable_Level") == "acceptable"
    assert status_name("Maximum_WallTime_Exceeded") == "time_limit"
    assert status_name("error: boom") == "error: boom"
    assert status_name("Some_New_Status") == "some_new_status"


def test_an_option_ipopt_refuses_is_an_option_error():
    class Refusing(ScriptedIpopt):
        def stats(self):
            return {"return_status": "Invalid_Option"}

    with pytest.raises(SolverOptionError, match="refused an option"):
        run(Refusing(), Homotopy())


@pytest.mark.parametrize("budget, steps", [(0.0, 1), (0.12, 2), (0.16, 3)])
def test_no_step_starts_that_would_end_past_the_budget_if_it_took_as_long_as_the_last(
    monkeypatch, budget, steps
):
    from types import SimpleNamespace

    import toolkit.homotopy as homotopy
    from toolkit.control.mpc import SolveTimeClock

    monkeypatch.setattr(homotopy, "time", SimpleNamespace(perf_counter=SolveTimeClock(0.05)))
    ipopt, hom = ScriptedIpopt(), Homotopy(tol=1e-9)
    hr = HomotopyRun(
        nlpsol=lambda warm: ipopt,
        step_data=lambda delta: (np.array([delta]), np.zeros(0)),
        residual=lambda w, p: dict.fromkeys(("residual", "max_abs_product", "max_min"), w[0]),
        homotopy=hom,
        pairs=True,
        exact=True,
    )
    hr.run(np.zeros(1), None, None, None, None, np.zeros(0), hom.deltas(), time_budget_s=budget)
    assert len(hr.log) == steps and hr.status == "time_limit"  # each step "took" 0.05 s
    assert hr.t_total == pytest.approx(0.05 * steps)
