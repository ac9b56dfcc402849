"""plots.png of an arm push: the top view first, named joint series, re-plan times in ms."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

import tasks.arm_pushing as ap
from tasks.arm_pushing.figure import arm_figure
from tasks.arm_pushing.scenarios import REACH


@pytest.fixture(scope="module")
def tiny_plan():
    sc = replace(ap.SCENARIOS["free"], name="tiny", goal=(0.12, 0.04, 0.0), duration=3.0, N=15,
                 obstacles=((0.06, 0.14, 0.03, 0.1),))  # fmt: skip
    model = ap.load_model(sc)
    plan = ap.plan(sc, model)
    assert plan.success, plan.status
    return sc, model, plan


def test_the_figure_starts_with_the_top_view_of_slider_obstacles_base_and_reach(tiny_plan):
    sc, model, plan = tiny_plan
    fig = arm_figure(sc, model, plan, {})
    top = fig.axes[0]
    assert top.get_aspect() == 1.0 and top.get_xlabel() == "x [m]"
    names = [t.get_text() for t in top.get_legend().get_texts()]
    for name in ("plan: slider", "start", "goal", "obstacles", "arm base (its axis)"):
        assert name in names
    region = [p for p in top.patches if p.get_label().startswith("goal region")][0]
    assert (region.r, region.width) == (REACH[1], pytest.approx(REACH[1] - REACH[0]))
    goal = [p for p in top.patches if p.get_label() == "goal"][0]
    np.testing.assert_allclose(goal.get_xy()[:4].mean(axis=0), sc.absolute_goal()[:2],
                               atol=1e-12)  # fmt: skip
    x0, x1 = top.get_xlim()
    assert x0 < 0 < REACH[1] < x1  # the base and the whole goal region are in view
    joints = fig.axes[1]
    assert [t.get_text() for t in joints.get_legend().get_texts()] == list(model.joints)
    assert len(fig.axes) == 4  # top view, joints, torques, clearances: no re-plans, no panel


def test_re_plan_times_are_drawn_in_milliseconds_against_the_budget(tiny_plan):
    sc, model, plan = tiny_plan
    reason = SimpleNamespace(missed_deadline=True)
    recs = [SimpleNamespace(t=0.1 * k, solve_time_s=0.05 + 0.1 * (k == 3), fallback=k == 3,
                            reason=reason) for k in range(1, 6)]  # fmt: skip
    fig = arm_figure(sc, model, plan, {}, recs, budget_s=0.14)
    ax = fig.axes[-1]
    assert ax.get_ylabel() == "re-plan time [ms]"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "budget 140 ms" in labels and "fallback: out of time (1)" in labels
    assert max(ax.get_ylim()) > 140
