"""Reach scenarios: frozen, validated on construction, obstacles as Coal boxes on the floor."""

import dataclasses

import coal
import numpy as np
import pytest

import tasks
from tasks.reach import FORMULATIONS, SCENARIOS, Scenario
from tasks.reach.scenarios import standing_box
from toolkit.errors import GeometryError, ProblemError
from toolkit.geometry.distance import query
from toolkit.geometry.shapes import sphere


def test_unknown_formulation_and_scenario_raise_errors_that_name_them():
    with pytest.raises(ProblemError, match="sdf"):
        tasks.scenario("reach", "two_boxes", formulation="sdf")
    with pytest.raises(ProblemError, match="nowhere"):
        tasks.scenario("reach", "nowhere")
    with pytest.raises(ProblemError, match="margin"):
        tasks.scenario("reach", "two_boxes", margin=0.0)


def test_every_formulation_is_a_scenario_field_of_the_built_in_reach():
    for f in FORMULATIONS:
        sc = tasks.scenario("reach", "two_boxes", formulation=f)
        assert isinstance(sc, Scenario) and sc.formulation == f
    with pytest.raises(dataclasses.FrozenInstanceError):
        SCENARIOS["two_boxes"].margin = 0.02


def test_a_standing_box_touches_the_floor_and_measures_its_half_sizes_in_coal():
    ob = standing_box("b", (0.3, -0.2), (0.05, 0.08), yaw=0.3, height=0.2)
    assert isinstance(ob.shape, coal.Box)
    v = ob.vertices()
    assert v[:, 2].min() == pytest.approx(0.0, abs=1e-12)
    assert v[:, 2].max() == pytest.approx(0.2, abs=1e-12)
    # a ball above the box's centre, on the floor's normal: Coal's distance is its clearance
    d = query(sphere(0.01), np.array([0.3, -0.2, 0.5]), np.eye(3), ob.shape, ob.position,
              ob.rotation).distance  # fmt: skip
    assert d == pytest.approx(0.5 - 0.2 - 0.01, abs=1e-9)
    for axis, half in ((0, 0.05), (1, 0.08)):  # beside the box along its yawed sides
        side = np.zeros(3)
        side[axis] = half + 0.1
        p = np.r_[0.3, -0.2, 0.1] + ob.rotation @ side
        d = query(sphere(0.01), p, np.eye(3), ob.shape, ob.position, ob.rotation).distance
        assert d == pytest.approx(0.1 - 0.01, abs=1e-9)
    with pytest.raises(GeometryError):
        standing_box("bad", (0.3, -0.2), (0.05, -0.08))
