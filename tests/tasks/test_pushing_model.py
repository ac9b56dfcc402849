"""Pushing model, scenarios, planar geometry: numbers from the MJCF, layouts checked in MuJoCo."""

import mujoco
import numpy as np
import pytest

from tasks.pushing.geometry import as_row, footprint, footprint_distance, square, squares
from tasks.pushing.model import PushingScene, load_model
from tasks.pushing.scenarios import SCENARIOS, random_tasks, scenario
from toolkit.errors import GeometryError, ModelError, ProblemError


def _mujoco_distances(scene, pose):
    """Slider-obstacle distances [m] from MuJoCo with the slider placed at a planar pose."""
    m = scene.model
    d = mujoco.MjData(m)
    q = [m.jnt_qposadr[m.joint(n).id] for n in ("slider_x", "slider_y", "slider_yaw")]
    d.qpos[q] = pose
    mujoco.mj_forward(m, d)
    box = m.geom("slider_box").id
    out = np.zeros(6)
    return [mujoco.mj_geomDistance(m, d, box, g, 1.0, out) for g in scene.obstacle_geom_ids()]


def test_planner_numbers_equal_the_mujoco_model_it_replays_in():
    scene = load_model(SCENARIOS["corridor"])
    m, par = scene.model, scene.params
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    box = m.geom("slider_box")
    assert (par.half_x, par.half_y) == tuple(box.size[:2])
    assert par.mass == pytest.approx(m.body("slider").subtreemass[0])
    assert par.mu_pusher == m.pair("pusher_slider").friction[0]
    assert par.pusher_radius == m.geom("pusher_tip").size[0]
    sup = [g for g in range(m.ngeom) if m.geom(g).name.startswith("support")]
    assert par.mu_ground == max(m.geom_friction[sup[0], 0], m.geom("table").friction[0])
    xy = d.geom_xpos[sup, :2] - d.xpos[m.body("slider").id, :2]
    assert par.c == pytest.approx(np.mean(np.linalg.norm(xy, axis=1)), rel=1e-12)
    assert par.f_max == pytest.approx(par.mu_ground * par.mass * 9.81, rel=1e-9)


def test_scenario_obstacles_become_mujoco_boxes_with_their_footprint():
    task = scenario("corridor", obstacles=(square(0.5, 0.62, 0.05), square(0.2, -0.3, 0.02)))
    scene = load_model(task)
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    for g, ob in zip(scene.obstacle_geom_ids(), task.obstacles, strict=True):
        R = d.geom_xmat[g].reshape(3, 3)
        corners = (
            d.geom_xpos[g][:2]
            + (np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * m.geom_size[g][:2]) @ R[:2, :2].T
        )
        np.testing.assert_allclose(corners, footprint(ob), atol=1e-12)
    assert as_row(task.obstacles[1]) == [0.2, -0.3, 0.02]


def test_rotated_obstacles_keep_their_yaw_in_mujoco():
    from toolkit.geometry.shapes import Obstacle

    ob = Obstacle.planar_box("obstacle_0", (0.3, 0.1), (0.08, 0.04), yaw=0.7)
    scene = PushingScene(obstacles=[ob])
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    R = d.geom_xmat[scene.obstacle_geom_ids()[0]].reshape(3, 3)
    assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(0.7)
    np.testing.assert_allclose(m.geom_size[scene.obstacle_geom_ids()[0]][:2], [0.04, 0.02])


def test_coal_footprint_distance_agrees_with_mujoco_apart_and_overlapping():
    rng = np.random.default_rng(1)
    obs = (square(0.0, 0.0, 0.04),)
    scene = load_model(scenario("straight", obstacles=obs))
    par = scene.params
    hits = 0
    for _ in range(30):
        # centres 7-14 cm apart: overlaps stay shallower than MuJoCo's vertical one (4 cm)
        r, a = rng.uniform(0.07, 0.14), rng.uniform(-np.pi, np.pi)
        pose = (r * np.cos(a), r * np.sin(a), rng.uniform(-np.pi, np.pi))
        d_mj = _mujoco_distances(scene, pose)[0]
        d_coal = footprint_distance(pose, par.half_x, par.half_y, obs[0])
        assert d_coal == pytest.approx(d_mj, abs=1e-6)
        hits += d_coal < 0
    assert 0 < hits < 30


def test_random_tasks_are_seeded_and_mujoco_sees_obstacles_off_start_and_goal():
    a, b = random_tasks(5, seed=3), random_tasks(5, seed=3)
    assert [t.goal for t in a] == [t.goal for t in b]
    assert [as_row(o) for t in a for o in t.obstacles] == [
        as_row(o) for t in b for o in t.obstacles
    ]
    assert [t.goal for t in random_tasks(5, seed=4)] != [t.goal for t in a]
    for t in a:
        assert max(abs(t.goal[0]), abs(t.goal[1])) <= 0.3
        assert np.hypot(*t.goal[:2]) >= 0.1
        scene = load_model(t)
        for pose in (t.start, t.goal):
            assert min(_mujoco_distances(scene, pose)) >= 0.03 - 1e-6


def test_bad_scene_inputs_raise_toolkit_errors(tmp_path):
    with pytest.raises(GeometryError):
        squares([(0.1, 0.1, -0.02)])
    with pytest.raises(GeometryError):
        PushingScene(obstacles=[(0.1, 0.1, 0.02)])
    with pytest.raises(ModelError, match="does not exist"):
        PushingScene(path=tmp_path / "none.xml")
    with pytest.raises(ModelError, match="positive"):
        PushingScene(mu_pusher=-0.1)
    with pytest.raises(ModelError, match="support grid"):
        PushingScene(support_grid=1)
    with pytest.raises(ProblemError, match="unknown scenario"):
        scenario("nope")
