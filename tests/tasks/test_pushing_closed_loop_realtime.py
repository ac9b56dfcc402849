"""The pushing closed loop at 25 Hz; the real-time re-plan path against Ipopt on its re-plans."""

import numpy as np
import pytest

from tasks.arm_pushing import closed_loop_defaults as arm_closed_loop_defaults
from tasks.pushing.closed_loop import mpc_solve_options, run_closed_loop
from tasks.pushing.closed_loop_options import FAST_RATE_N, closed_loop_defaults
from tasks.pushing.model import load_model
from tasks.pushing.problem import build_problem
from tasks.pushing.replan_paths import ipopt_variants
from tasks.pushing.scenarios import scenario
from tasks.pushing.solve import plan
from toolkit.control.compare import replay_recorded, side_by_side
from toolkit.control.interior import Interior, InteriorError, InteriorSolver
from toolkit.control.realtime import RealTimeSolver
from toolkit.control.stagewise import StagewiseError
from toolkit.errors import ProblemError
from toolkit.solve import Solver

AT_25_HZ = closed_loop_defaults().at_rate(25).changed(time_budget_s=None)
"""The point pusher's closed loop re-planning at 25 Hz, without a wall budget (deterministic)."""


@pytest.fixture(scope="module")
def corridor_25hz():
    task = scenario("corridor")
    model = load_model(task)
    nominal = plan(task, model)
    assert nominal.success, nominal.summary()
    return run_closed_loop(task, model, nominal, AT_25_HZ, record=True)


def test_the_corridor_closed_loop_at_25_hz_without_a_budget_ends_within_the_targets(
    corridor_25hz,
):
    _, rep, ctrl = corridor_25hz
    assert rep["replan_rate_hz"] == 25.0 and rep["replan_solver"] == "ipopt"
    assert rep["replans"] > 200  # 0.04 s apart over the ~9 s push
    assert rep["final_position_error_m"] <= 0.015
    assert np.degrees(rep["final_heading_error_rad"]) <= 4.0
    assert rep["max_penetration_m"] == 0.0
    assert rep["failed_solves"] == 0 and rep["late_commands"] == 0
    cpu = [r.cpu_time_s for r in ctrl.records]
    assert rep["replan_cpu_time_p95_s"] == pytest.approx(np.percentile(cpu, 95))


def test_the_fast_paths_reach_ipopts_solution_on_recorded_re_plans(corridor_25hz, monkeypatch):
    _, _, ctrl = corridor_25hz
    monkeypatch.setattr(ctrl.rh, "recorded", ctrl.rh.recorded[-12:])  # the last: 10 intervals
    rows = replay_recorded(ctrl.rh, variants=ipopt_variants())
    alone = [(r["realtime_alone"], r["ipopt"]) for r in rows]
    converged = [(a, b) for a, b in alone if a["status"] == "solved"]
    assert len(converged) >= 8  # measured: 8 of 12 at 25 Hz's 20 intervals (10 of 12 at 30)
    for a, b in converged:
        assert b["status"] == "solved"
        assert abs(a["objective"] - b["objective"]) <= 1e-5 * (1 + abs(b["objective"]))
        assert a["max_violation"] <= 1e-8 and a["max_complementarity"] <= 1e-8
    for r in rows:  # with its fallback the path always ends with a solved plan
        assert r["realtime"]["status"] == r["interior"]["status"] == "solved"
        # the interior-point iterations alone reach Ipopt's solution on each (measured: 12 of 12,
        # costs within 6e-7, in 7-13 iterations)
        a, b = r["interior_alone"], r["ipopt"]
        assert a["status"] == "solved" and a["solver"] == "interior"
        assert abs(a["objective"] - b["objective"]) <= 1e-5 * (1 + abs(b["objective"]))
        assert a["max_violation"] <= 1e-7 and a["max_complementarity"] <= 1e-7
        # without MUMPS's scaling pass (REPLAN_IPOPT) Ipopt reaches the class defaults' point
        ref, mine = r["ipopt_class_defaults"], r["ipopt"]
        assert ref["status"] == mine["status"] == "solved"
        assert ref["iterations"] == mine["iterations"]
        assert abs(ref["objective"] - mine["objective"]) <= 1e-9 * (1 + abs(ref["objective"]))
    tagged = [{"task": "corridor", "condition": "clean", **r} for r in rows]  # as the benchmark's
    summ = {s["path"]: s for s in side_by_side(tagged)}
    assert list(summ) == ["ipopt", "realtime", "realtime_alone", "interior", "interior_alone",
                          "ipopt_class_defaults"]  # fmt: skip
    assert summ["realtime_alone"]["by_realtime"] == len(converged)
    assert summ["interior_alone"]["by_realtime"] == summ["interior"]["by_realtime"] == len(rows)
    assert summ["ipopt"]["cost_diff_max"] == 0.0
    assert summ["ipopt_class_defaults"]["solved"] == len(rows)
    with pytest.raises(ProblemError, match="taken"):
        replay_recorded(ctrl.rh, variants={"ipopt": mpc_solve_options()})


def _interior_and_ipopt(ctrl, index: int, interior: Interior | None = None):
    key, kw = ctrl.rh.recorded[index]
    ip = ctrl.rh.solvers[key]
    args = {k: v for k, v in kw.items() if k != "time_budget_s"}
    return InteriorSolver(ip.problem, ip.options, interior).attempt(**args), ip.solve(**args)


def test_the_interior_path_takes_the_homotopys_steps_a_re_plan_resumes(corridor_25hz):
    _, _, ctrl = corridor_25hz
    # the second re-plan resumes the first one's δ = 0.1 (measured: two steps, 0.1 and 0.01)
    plan_, ref = _interior_and_ipopt(ctrl, 1)
    deltas = [e["delta"] for e in plan_.stats["homotopy_log"]]
    assert ref.success and plan_.success and plan_.stats["replan_solver"] == "interior"
    assert len(deltas) >= 2 and deltas == sorted(deltas, reverse=True)
    assert plan_.stats["final_delta"] == deltas[-1] == pytest.approx(ref.stats["final_delta"])
    assert plan_.stats["max_complementarity_residual"] <= mpc_solve_options().homotopy.tol
    assert plan_.stats["objective"] == pytest.approx(ref.stats["objective"], rel=1e-5)


def test_a_failed_interior_step_is_retried_with_a_larger_barrier_parameter(corridor_25hz):
    _, _, ctrl = corridor_25hz
    # measured: re-plans 129 and 210 of 242 fail from μ = 1e-4 and are solved from 1e-2
    retried = []
    for index in range(120, 135):
        plan_, ref = _interior_and_ipopt(ctrl, index)
        if plan_.stats["interior_retries"] and plan_.success:
            retried.append(index)
            assert plan_.stats["objective"] == pytest.approx(ref.stats["objective"], rel=1e-5)
            assert plan_.stats["max_dynamics_defect"] <= 1e-8
    assert retried
    once, _ = _interior_and_ipopt(ctrl, retried[0], Interior(interior_retry_mu=None))
    assert not once.success and once.stats["interior_retries"] == 0


def test_the_iterations_prepared_from_the_measured_start_are_the_ones_the_re_plans_use(
    corridor_25hz,
):
    _, _, ctrl = corridor_25hz
    key, first = ctrl.rh.recorded[0]
    ip = ctrl.rh.solvers[key]
    prepared = InteriorSolver(ip.problem, ip.options)
    prepared.prepare(first["initial"])  # what the closed loop does before its timed re-plans
    declared = InteriorSolver(ip.problem, ip.options)
    declared.prepare()  # the declared start leaves the contact coordinate free
    assert set(prepared._instances) != set(declared._instances)
    later = [kw for k, kw in ctrl.rh.recorded[:40] if k == key]
    for kw in later[:: max(1, len(later) // 4)]:
        plan_ = prepared.attempt(**{k: v for k, v in kw.items() if k != "time_budget_s"})
        assert plan_.stats["replan_solver"] == "interior"
    assert len(prepared._instances) == 1  # no iterations built during the re-plans


@pytest.mark.parametrize(
    ("name", "why"), [("mode_sequence", "phase"), ("min_time", "free duration")]
)
def test_the_real_time_path_refuses_a_problem_it_cannot_state(name, why):
    task = scenario(name)
    prob, _ = build_problem(task, load_model(task).params)
    with pytest.raises(StagewiseError, match=why):
        RealTimeSolver(prob, mpc_solve_options())


def test_the_interior_path_re_solves_a_multi_phase_push_the_held_mode_path_cannot_state():
    task = scenario("mode_sequence")  # two phases: the held-mode path refuses it (above)
    prob, _ = build_problem(task, load_model(task).params)
    ref = Solver(prob, mpc_solve_options()).solve()
    assert ref.success, ref.summary()
    again = InteriorSolver(prob, mpc_solve_options()).attempt(guess=ref)
    assert again.success and again.stats["replan_solver"] == "interior"
    assert again.stats["iterations"] <= 15  # measured: 8 from Ipopt's solution
    assert again.stats["objective"] == pytest.approx(ref.stats["objective"], rel=1e-5)
    assert issubclass(InteriorError, ProblemError)


def test_the_rate_sets_the_period_a_35_ms_budget_and_20_intervals_at_25_hz_and_leaves_10_hz():
    base = closed_loop_defaults()
    fast = base.at_rate(25)
    assert fast.grid.replan_period == pytest.approx(0.04)
    assert fast.deadline.time_budget_s == pytest.approx(0.035)
    assert (fast.grid.N, fast.grid.fewest_intervals) == (FAST_RATE_N, base.grid.fewest_intervals)
    assert fast.replanning.warm_from_unfinished and not base.replanning.warm_from_unfinished
    arm = arm_closed_loop_defaults().at_rate(25).grid  # 30 intervals that never coarsen
    assert (arm.N, arm.fewest_intervals) == (FAST_RATE_N, FAST_RATE_N)
    assert fast.changed(N=30).grid.N == 30  # a choice made after the rate stays
    # the point pusher's re-plans drop MUMPS's scaling pass; the arm's keep Ipopt's defaults
    assert base.replanning.solve_options.ipopt["mumps_scaling"] == 0
    assert arm_closed_loop_defaults().replanning.solve_options.ipopt == {"max_iter": 200}
    assert base.changed(N=12, fewest_intervals=12).at_rate(25).grid.N == 12
    assert base.at_rate(10) == base
    assert base.changed(time_budget_s=None).at_rate(25).deadline.time_budget_s is None
    with pytest.raises(ProblemError, match="re-plan rate"):
        base.at_rate(0)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("path", "fewest_solved"),
    [("realtime", 1), ("interior", 0.7 * 242)],  # interior measured: 200 of 242 (untimed)
)
def test_the_corridor_at_25_hz_on_a_fast_path_ends_within_the_targets(path, fewest_solved):
    task = scenario("corridor")
    model = load_model(task)
    nominal = plan(task, model)
    _, rep, ctrl = run_closed_loop(task, model, nominal, AT_25_HZ.changed(replan_solver=path))
    assert rep["replan_solver"] == path and rep["replans"] == 242
    if path == "interior":  # each level's iterations were prepared from the measured start
        assert [len(s._instances) for s in ctrl.rh.solvers.values()] == [1] * len(ctrl.levels)
    assert rep["realtime_solved"] >= fewest_solved
    assert rep["final_position_error_m"] <= 0.015
    assert np.degrees(rep["final_heading_error_rad"]) <= 4.0
    assert rep["max_penetration_m"] == 0.0 and rep["late_commands"] == 0
