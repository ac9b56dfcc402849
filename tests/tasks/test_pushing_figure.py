"""plots.png of a pushing run: the top view first, distinct run colours, degrees, panels."""

from dataclasses import replace

import numpy as np
import pytest
from matplotlib.colors import to_rgb

from tasks.pushing.figure import pushing_figure, write_plots
from tasks.pushing.geometry import square
from tasks.pushing.model import load_model
from tasks.pushing.outputs import COLORS
from tasks.pushing.problem import solve_options
from tasks.pushing.reference import pusher_reference
from tasks.pushing.replay import replay
from tasks.pushing.scenarios import scenario
from tasks.pushing.solve import plan as plan_push
from tasks.pushing.validate import audit


@pytest.fixture(scope="module")
def two_intervals():
    task = scenario("slipping", N=2, obstacles=())
    scene = load_model(task)
    p = plan_push(task, scene, options=solve_options(reformulation="per_pair"))
    assert p.success, p.summary()
    ref = pusher_reference(p, task, scene.params)
    rollout, _ = replay(scene, ref)
    return task, scene, p, ref, rollout


def test_the_figure_of_a_two_interval_plan_starts_with_the_top_view(two_intervals, tmp_path):
    task, scene, p, ref, rollout = two_intervals
    fig = pushing_figure(p, task, scene.params, ref, rollout)
    top = fig.axes[0]
    assert top.get_aspect() == 1.0 and top.get_xlabel() == "x [m]"
    labels = top.get_legend().get_texts()
    names = [t.get_text() for t in labels]
    assert names[:2] == ["plan: slider", "MuJoCo open loop: slider"]
    assert "goal" in names and "start" in names
    # the goal footprint is drawn at the goal pose
    goal = [q for q in top.patches if q.get_label() == "goal"][0]
    np.testing.assert_allclose(goal.get_xy()[:4].mean(axis=0), task.goal[:2], atol=1e-12)
    # heading in degrees, plan and open loop in their own colours
    heading = [ax for ax in fig.axes if ax.get_ylabel() == "heading [deg]"][0]
    plan_line, ol_line = heading.lines[:2]
    np.testing.assert_allclose(plan_line.get_ydata(), np.degrees(ref.slider_pose[:, 2]))
    assert to_rgb(plan_line.get_color()) == COLORS["plan"]
    assert to_rgb(ol_line.get_color()) == COLORS["open loop"]
    # the per-pair homotopy took several steps: its panel is there
    assert len(p.stats["homotopy_log"]) > 1
    assert fig.axes[-1].get_xlabel() == "homotopy step"
    png = write_plots(tmp_path / "plots.png", p, task, scene.params, ref, rollout)
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_one_homotopy_step_draws_no_homotopy_panel_and_a_failed_audit_is_marked(two_intervals):
    task, scene, p, ref, _ = two_intervals
    one = replace(p, stats={**p.stats, "homotopy_log": p.stats["homotopy_log"][:1]})
    mid = ref.slider_pose[len(ref.t) // 2]  # an obstacle on the planned path
    blocked = scenario("slipping", N=2, obstacles=(square(mid[0], mid[1], 0.01),))
    check = audit(one, ref, blocked, scene.params)
    assert not check["passed"] and check["status"] == "unsafe_between_nodes"
    fig = pushing_figure(one, blocked, scene.params, ref, audit=check)
    assert all(ax.get_xlabel() != "homotopy step" for ax in fig.axes)
    marked = [q for q in fig.axes[0].patches if q.get_label().startswith("audit: in obstacle")]
    assert len(marked) == 1


def test_the_replan_panel_shows_the_budget_the_step_limit_and_fallbacks_by_cause(two_intervals):
    from toolkit.control import Deadline, ReplanReason, ReplanRecord
    from toolkit.control.replanning import STEP_SHARE

    task, scene, p, ref, rollout = two_intervals
    recs = [ReplanRecord(0.1, "solved", 0.03, 9, False), ReplanRecord(0.2, "time_limit", 0.1, 30,
            True, ReplanReason.TIME_LIMIT), ReplanRecord(0.3, "infeasible", 0.05, 12, True,
            ReplanReason.FAILED)]  # fmt: skip
    deadline = Deadline(time_budget_s=0.14)
    fig = pushing_figure(p, task, scene.params, ref, rollout, None, recs, deadline=deadline)
    ax = [a for a in fig.axes if a.get_ylabel() == "re-plan time [ms]"][0]
    labels = ax.get_legend_handles_labels()[1]
    assert "budget 140" in labels and f"Ipopt step limit {1e3 * STEP_SHARE * 0.14:.0f}" in labels
    assert "fallback: out of time (1)" in labels and "fallback: solve failed (1)" in labels
