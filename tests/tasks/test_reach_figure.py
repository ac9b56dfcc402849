"""plots.png of a reach: a top view of the arm and the boxes first, then named joint series."""

import numpy as np
import pytest

from tasks.reach.figure import reach_figure
from tasks.reach.model import load_model
from tasks.reach.scenarios import SCENARIOS
from tasks.reach.solve import plan


@pytest.fixture(scope="module")
def reach_plan():
    sc = SCENARIOS["two_boxes"]
    model = load_model(sc)
    return sc, model, plan(sc, model)


def test_the_top_view_draws_the_arm_the_boxes_start_and_goal_first(reach_plan):
    sc, model, p = reach_plan
    fig = reach_figure(sc, model, p, None)
    top = fig.axes[0]
    assert top.get_aspect() == 1.0 and top.get_xlabel() == "x [m]"
    names = [t.get_text() for t in top.get_legend().get_texts()]
    assert names[0] == "boxes" and "start A" in names and "goal B" in names
    assert sum(n.startswith("arm at t = ") for n in names) == 6
    boxes = [q for q in top.patches if q.get_label() == "boxes"]
    centre = boxes[0].get_xy()[:4].mean(axis=0)
    np.testing.assert_allclose(centre, next(iter(model.boxes.values()))[0][:2], atol=1e-9)
    # the last pose's last link ends at the goal (the end effector reaches B)
    ends = [line.get_xydata()[-1] for line in top.lines if line.get_label() == "plan: end effector"]
    np.testing.assert_allclose(ends[0], sc.goal, atol=1e-3)
    joints = fig.axes[1]
    assert [t.get_text() for t in joints.get_legend().get_texts()] == [
        "plan: joint 1", "plan: joint 2", "plan: joint 3"]  # fmt: skip
