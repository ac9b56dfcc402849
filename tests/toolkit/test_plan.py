"""Plan save/load round trips, atomic writes and refusal of foreign files."""

import os

import numpy as np
import pytest

from toolkit.errors import PlanFileError, ProblemError
from toolkit.plan import Plan
from toolkit.solve import Solver


@pytest.fixture(scope="module")
def solved(cartpole):
    solver = Solver(cartpole.soft_walls())
    return solver, solver.solve()


def test_plan_round_trips_through_npz(tmp_path, solved):
    _, plan = solved
    path = plan.save(tmp_path / "plan.npz")
    back = Plan.load(path)
    assert back.status == plan.status and back.phases == plan.phases
    np.testing.assert_array_equal(back.x("q"), plan.x("q"))
    np.testing.assert_array_equal(back.y("lam"), plan.y("lam"))
    np.testing.assert_array_equal(back.t(), plan.t())
    assert back.stats["homotopy_log"] == plan.stats["homotopy_log"]


def test_a_loaded_plan_warm_starts_the_same_problem(tmp_path, solved):
    solver, plan = solved
    assert plan.success
    back = Plan.load(plan.save(tmp_path / "p.npz"))
    warm = solver.solve(guess=back)
    assert warm.success
    assert warm.stats["iterations"] < plan.stats["iterations"]


def test_saving_over_an_existing_file_is_atomic(tmp_path, solved, monkeypatch):
    _, plan = solved
    path = plan.save(tmp_path / "keep.npz")
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError):
        plan.save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["keep.npz"]


def test_loading_a_file_that_is_not_a_plan_is_refused(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(3))
    with pytest.raises(PlanFileError, match="not a plan"):
        Plan.load(bad)
    with pytest.raises(PlanFileError, match="not found"):
        Plan.load(tmp_path / "missing.npz")
    text = tmp_path / "text.npz"
    text.write_text("hello")
    with pytest.raises(PlanFileError):
        Plan.load(text)
    assert os.path.exists(text)


def test_unknown_names_in_a_plan_are_reported(solved):
    _, plan = solved
    with pytest.raises(ProblemError, match="no state named 'nope'"):
        plan.x("nope")


def test_times_and_trajectories_of_two_phases_join_at_the_shared_switch_node():
    from toolkit.problem import Problem
    from toolkit.solve import solve

    prob = Problem("ramp")
    x = prob.state("x", 1, initial=0.0)
    prob.phase("slow", N=4, duration=2.0).ode(x, 1.0)
    prob.phase("fast", N=2, duration=1.0).ode(x, 3.0)
    plan = solve(prob)
    np.testing.assert_allclose(plan.t(), [0, 0.5, 1, 1.5, 2, 2.5, 3])
    np.testing.assert_allclose(plan.t("fast"), [2, 2.5, 3])
    np.testing.assert_allclose(plan.t_intervals(), [0.5, 1, 1.5, 2, 2.5, 3])
    np.testing.assert_allclose(plan.x("x")[:, 0], [0, 0.5, 1, 1.5, 2, 3.5, 5], atol=1e-9)
    assert plan.duration == pytest.approx(3.0) and plan.x("x", "fast").shape == (3, 1)
    assert "solved" in plan.summary()


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (b"", "empty"),
        (b"x,y\n1,2\n", "not an .npz archive"),
        (None, "not an .npz archive"),  # the first half of a real plan file
    ],
)
def test_corrupt_plan_files_raise_plan_file_error_naming_the_file(tmp_path, solved, content,
                                                                  reason):  # fmt: skip
    _, plan = solved
    bad = tmp_path / "plan.npz"
    if content is None:
        whole = plan.save(tmp_path / "whole.npz").read_bytes()
        content = whole[: len(whole) // 2]
    bad.write_bytes(content)
    with pytest.raises(PlanFileError) as err:
        Plan.load(bad)
    assert str(bad) in str(err.value) and reason in str(err.value)


def test_a_plan_archive_with_broken_metadata_is_refused_naming_the_file(tmp_path):
    bad = tmp_path / "plan.npz"
    np.savez(bad, meta_json=np.array('{"format_version": 1, "problem": "p"}'))
    with pytest.raises(PlanFileError, match="bad metadata") as err:
        Plan.load(bad)
    assert str(bad) in str(err.value)


def test_a_plan_repr_names_problem_status_phases_and_trajectories(solved):
    _, plan = solved
    text = repr(plan)
    assert text.startswith(f"Plan({plan.problem!r}, status={plan.status!r}")
    for ph in plan.phases:
        assert f"{ph} (N={plan.grid[ph]}" in text
    assert "'q'" in text and "'lam'" in text and "\n" not in text
