"""Reach problem: the contract, the guess and the structure of both obstacle formulations."""

import dataclasses

import numpy as np
import pytest

import tasks.reach
from tasks.reach import SCENARIOS, build, load_model
from tasks.reach.model import ee_positions
from tasks.reach.problem import build_with_guess
from toolkit.task import TaskProblem, check_task

SCENARIO = SCENARIOS["two_boxes"]


@pytest.fixture(scope="module")
def model():
    return load_model(SCENARIO)


def test_the_reach_package_follows_the_task_contract():
    check_task(tasks.reach)


def test_the_guess_starts_at_the_start_and_ends_with_the_end_effector_on_the_goal(model):
    tp = build(SCENARIO, model)
    assert isinstance(tp, TaskProblem)
    q = tp.guess["q"]
    assert q.shape == (SCENARIO.N + 1, 3)
    np.testing.assert_allclose(q[0], SCENARIO.q_start)
    ee = ee_positions(model.mj_model, q[-1:])[0]  # MuJoCo's site, not the planner's kinematics
    np.testing.assert_allclose(ee[:2], SCENARIO.goal, atol=1e-9)
    assert np.all(q >= model.q_lo) and np.all(q <= model.q_hi)
    dt = SCENARIO.duration / SCENARIO.N
    np.testing.assert_allclose(tp.guess["v"][1:-1], (q[2:] - q[:-2]) / (2 * dt), atol=1e-12)


def test_the_polytope_form_adds_separation_variables_per_kept_pair_and_node(model):
    sc = dataclasses.replace(SCENARIO, formulation="polytope")
    tau = np.full((SCENARIO.N, 3), 0.5)
    tp = build_with_guess(sc, model, tau_guess=tau)
    pairs = model.pairs(SCENARIO.margin)
    kkt = {k for k in tp.guess if k not in ("q", "v", "tau")}
    assert len(kkt) == 4 * len(pairs)  # a, nu, lam, dsq per pair
    for k in kkt:
        assert len(tp.guess[k]) == SCENARIO.N
    np.testing.assert_allclose(tp.guess["tau"], tau)
    assert tp.solve_options.reformulation == "per_step"
    assert tp.problem.name == "reach_two_boxes_polytope"
