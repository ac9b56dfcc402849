"""Belt-drive scenarios and the scene generated from them."""

import warnings

import mujoco
import numpy as np
import pytest
from tasks.models import path as model_path

import tasks
import tasks.belt_drive
from tasks.belt_drive.scenarios import NOMINAL, SCENARIOS, Scenario
from tasks.belt_drive.scene import HANDS, compile_scene, scene_xml
from toolkit.errors import ProblemError
from toolkit.task import check_task


def test_the_package_follows_the_task_contract():
    check_task(tasks.belt_drive)
    assert tasks.get("belt_drive") is tasks.belt_drive


def test_scene_file_is_the_generated_nominal_scene():
    assert model_path("belt_drive").read_text() == scene_xml(NOMINAL)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_compiles_and_steps_without_warnings_with_its_pulley_where_it_says(name):
    scen = SCENARIOS[name]
    model = compile_scene(scen, (5, scen.n_vertices - 5))
    data = mujoco.MjData(model)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(300):
            mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))
    assert all(w.number == 0 for w in data.warning)
    assert model.flex_vertnum[0] == scen.n_vertices
    grasps = {model.eq(i).name for i in range(model.neq) if model.eq(i).name.startswith(HANDS)}
    assert grasps == {f"{h}_{v}" for h in HANDS for v in (5, scen.n_vertices - 5)}
    np.testing.assert_allclose(data.xpos[model.body("pulley2").id][:2], [scen.x2, scen.y2])
    # the belt rests on the table around pulley 1 and keeps its length while it settles
    v = data.flexvert_xpos
    assert np.all(v[:, 2] > 0) and np.all(v[:, 2] < 2 * scen.vertex_radius)
    length = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).sum()
    assert length == pytest.approx(scen.n_vertices * scen.spacing, rel=1e-3)


def test_scenarios_are_the_nominal_layout_with_pulley_two_moved():
    x2 = {k: s.x2 for k, s in SCENARIOS.items()}
    assert x2["near"] == pytest.approx(x2["nominal"] - 0.02)
    assert x2["far"] == pytest.approx(x2["nominal"] + 0.02)
    assert x2["too_far"] > 2 * x2["nominal"]


def test_bad_layouts_and_grasps_raise_problem_errors():
    with pytest.raises(ProblemError, match="unknown scenario"):
        tasks.scenario("belt_drive", "nope")
    with pytest.raises(ProblemError, match="grasp vertex"):
        scene_xml(NOMINAL, grasp_vertices=(NOMINAL.n_vertices,))
    with pytest.raises(ProblemError, match="overlap"):
        scene_xml(Scenario(x2=0.05))
    with pytest.raises(ProblemError, match="spacing"):
        scene_xml(Scenario(spacing=0.009))
    with pytest.raises(ProblemError, match="r2 must be > 0"):
        scene_xml(tasks.scenario("belt_drive", "nominal", r2=0.0))
