"""Solve options: refused linear solvers and reformulations, the Ipopt option set of an NLP."""

import os

import pytest

from toolkit.complementarity import Homotopy
from toolkit.errors import SolverOptionError
from toolkit.options import (
    RELAXATION_DELTA0,
    RELAXATION_FACTOR,
    SolveOptions,
    WarmStart,
    ipopt_options,
    one_blas_thread,
)
from toolkit.problem import Problem
from toolkit.solve import Solver


@pytest.mark.parametrize("ls", ["pardiso", "ma27", "superlu"])
def test_unusable_linear_solvers_are_refused(ls):
    with pytest.raises(SolverOptionError, match=ls):
        SolveOptions(ipopt={"linear_solver": ls})


def test_unknown_reformulations_are_refused_and_aliases_accepted():
    with pytest.raises(SolverOptionError, match="reformulation"):
        SolveOptions(reformulation="smoothing")
    assert SolveOptions(reformulation="2b").reformulation == "per_step"
    with pytest.raises(SolverOptionError, match="malformed"):
        SolveOptions(ipopt={"max iter": 3})


def test_the_ipopt_set_depends_on_pairs_externals_and_warm_starts_and_user_options_win():
    opts = SolveOptions(ipopt={"max_iter": 7, "mu_init": 0.5})
    smooth = ipopt_options(opts, has_externals=False, has_pairs=False, warm=False)
    assert smooth["mu_strategy"] == "adaptive" and "constr_viol_tol" not in smooth
    assert smooth["max_iter"] == 7 and smooth["linear_solver"] == "mumps"
    ext = ipopt_options(opts, has_externals=True, has_pairs=True, warm=True)
    assert "mu_strategy" not in ext and ext["constr_viol_tol"] == 1e-10
    assert ext["warm_start_init_point"] == "yes" and ext["max_iter"] == 7
    assert ext["mu_init"] == WarmStart().mu_init  # the warm instance's own barrier start
    cold = ipopt_options(opts, has_externals=True, has_pairs=True, warm=False)
    assert cold["mu_init"] == 0.5 and "warm_start_init_point" not in cold


def test_warm_start_settings_are_typed_and_refused_among_the_plain_ipopt_options():
    warm = WarmStart(mult_bound_push=1e-2, bound_push=1e-5, mu_init=1e-3)
    ip = ipopt_options(SolveOptions(warm=warm), False, True, warm=True)
    assert ip["warm_start_mult_bound_push"] == 1e-2 and ip["warm_start_bound_push"] == 1e-5
    assert ip["mu_init"] == 1e-3
    with pytest.raises(SolverOptionError, match="WarmStart"):
        SolveOptions(ipopt={"warm_start_mult_bound_push": 1e-3})
    with pytest.raises(SolverOptionError, match="warm_start_duals"):
        SolveOptions(ipopt={"warm_start_init_point": "yes"})
    with pytest.raises(SolverOptionError, match="mult_bound_push"):
        WarmStart(mult_bound_push=0.0)
    with pytest.raises(SolverOptionError, match="WarmStart"):
        SolveOptions(warm={"mu_init": 1e-3})


def test_with_ipopt_merges_checked_options_into_a_copy():
    base = SolveOptions(ipopt={"max_iter": 7})
    more = base.with_ipopt(mu_strategy="monotone", max_iter=9)
    assert more.ipopt == {"max_iter": 9, "mu_strategy": "monotone"}
    assert base.ipopt == {"max_iter": 7}
    with pytest.raises(SolverOptionError, match="pardiso"):
        base.with_ipopt(linear_solver="pardiso")


def test_a_plan_records_the_options_of_every_ipopt_instance_it_ran():
    prob = Problem("walls")
    x = prob.state("x", 1, initial=0.0)
    u = prob.control("u", 1, lb=-1, ub=1)
    ph = prob.phase("move", N=5, duration=1.0)
    ph.ode(x, u)
    ph.complementarity(x + 1, 1 - x)
    ph.running_cost(u**2 + (x - 0.5) ** 2)
    opts = SolveOptions(warm_start_duals=True, warm=WarmStart(mult_bound_push=1e-2))
    plan = Solver(prob, opts).solve()
    rec = plan.stats["ipopt_options"]
    assert rec["cold"]["constr_viol_tol"] == 1e-10 and "warm_start_init_point" not in rec["cold"]
    assert rec["warm"]["warm_start_mult_bound_push"] == 1e-2


def test_the_default_schedule_depends_on_the_reformulation_and_a_given_one_is_kept():
    hom = SolveOptions().homotopy
    assert (hom.delta0, hom.factor, hom.delta_min) == (RELAXATION_DELTA0, RELAXATION_FACTOR, 1e-8)
    assert hom.deltas() == pytest.approx([1e-2, 1e-4, 1e-6, 1e-8])
    assert SolveOptions(reformulation="per_step").homotopy == hom
    assert SolveOptions(reformulation="penalty").homotopy == Homotopy()
    assert SolveOptions(homotopy=Homotopy(delta0=0.5)).homotopy.delta0 == 0.5
    with pytest.raises(SolverOptionError, match="homotopy"):
        SolveOptions(homotopy={"delta0": 0.5})


def test_a_solver_runs_ipopts_blas_on_one_thread_unless_the_environment_says_otherwise(
    monkeypatch,
):
    prob = Problem("blas")
    x = prob.state("x", 1, initial=0.0)
    u = prob.control("u", 1, lb=-1, ub=1)
    ph = prob.phase("move", N=5, duration=1.0)
    ph.ode(x, u)
    ph.running_cost(u**2)
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    Solver(prob)
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    one_blas_thread()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "2"
