import mujoco
import numpy as np
import pytest

from tasks.pushing.calibration import calibrate
from tasks.pushing.problem import (
    SCENARIOS,
    build_problem,
    pusher_reference,
    random_tasks,
    scenario,
)
from tasks.pushing.quasi_static import simulate_quasi_static
from tasks.pushing.replay import replay
from tasks.pushing.scene import Obstacle, PushingScene
from tasks.pushing.sim import PusherCommand, PushingSim
from tasks.pushing.solve import plan_push
from toolkit.errors import InfeasibleError
from toolkit.plan import Plan
from toolkit.solve import SolveOptions, solve

OPTS = dict(ipopt={"max_iter": 3000, "print_level": 0, "sb": "yes"})


def _solve(task, scene):
    prob, guess = build_problem(task, scene.params)
    return solve(prob, SolveOptions(**OPTS), guess=guess)


def _stroke(scene, offset, angle_deg, duration=3.0, **kw):
    par = scene.params
    sim = PushingSim(scene, **kw)
    start = np.array([-par.half_x - par.pusher_radius, offset])
    vel = 0.05 * np.array([np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))])
    sim.reset(np.zeros(3), start)
    return sim.rollout(lambda st: PusherCommand(start + vel * st.t, vel), duration)


def test_planner_numbers_equal_the_mujoco_model_it_replays_in():
    scene = scenario("corridor").scene()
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
    task = scenario("corridor")
    assert len(scene.obstacle_geom_ids()) == len(task.obstacles) == 2
    assert np.allclose(m.geom("obstacle_0").pos[:2], [0.5, 0.62])


def test_quasi_static_model_matches_mujoco_on_rotating_pushes():
    scene = PushingScene()
    par = scene.params
    for off, ang in ((0.02, 25.0), (-0.03, -30.0)):
        ro = _stroke(scene, off, ang)
        qs, _ = simulate_quasi_static(
            ro.pusher_xy, ro.slider_pose[0], par.half_x, par.half_y, par.c, par.mu_pusher,
            par.pusher_radius,
        )  # fmt: skip
        assert abs(ro.slider_pose[-1, 2]) > 0.5  # the push really turns the slider
        assert np.linalg.norm(qs[-1, :2] - ro.slider_pose[-1, :2]) < 0.005
        assert abs(qs[-1, 2] - ro.slider_pose[-1, 2]) < np.radians(3)


def test_vertical_friction_at_the_pusher_is_removed_by_the_anisotropic_pair():
    scene = PushingScene()
    plain = _stroke(scene, 0.0, 0.0, duration=1.0, frictionless_vertical=False)
    fixed = _stroke(scene, 0.0, 0.0, duration=1.0)
    assert plain.vertical_friction_ratio.max() > 0.1
    assert fixed.vertical_friction_ratio.max() < 1e-3
    assert fixed.in_contact[10:].all()


def test_calibration_recovers_known_c_and_mu_within_ten_percent():
    scene = PushingScene(mu_pusher=0.5, support_grid=4, support_extent=0.6)
    cal = calibrate(scene, x0=(0.04, 0.25))
    assert cal.c == pytest.approx(scene.params.c, rel=0.10)
    assert cal.mu_pusher == pytest.approx(0.5, rel=0.10)
    assert cal.rms_after_m <= cal.rms_before_m


def test_straight_push_replays_in_mujoco_to_five_millimetres():
    task = scenario("straight")
    scene = task.scene()
    plan = _solve(task, scene)
    assert plan.success
    assert plan.stats["max_complementarity_residual"] <= 1e-6
    ref = pusher_reference(plan, task, scene.params)
    _, rep = replay(scene, ref)
    assert rep["final_position_error_m"] <= 0.005
    assert rep["final_heading_error_rad"] <= np.radians(1)
    assert rep["contact_agreement"] > 0.95


def test_plan_save_load_replay_gives_the_same_rollout(tmp_path):
    task = scenario("straight", goal=(0.1, 0.0, 0.0), N=20, duration=2.0)
    scene = task.scene()
    plan = _solve(task, scene)
    plan.save(tmp_path / "plan.npz")
    back = Plan.load(tmp_path / "plan.npz")
    ro1, _ = replay(scene, pusher_reference(plan, task, scene.params))
    ro2, _ = replay(scene, pusher_reference(back, task, scene.params))
    assert np.array_equal(ro1.slider_pose, ro2.slider_pose)


def test_goal_inside_an_obstacle_or_obstacle_on_the_start_is_refused():
    scene = PushingScene()
    with pytest.raises(InfeasibleError, match="goal"):
        build_problem(scenario("corridor", goal=(0.5, 0.62, 0.0)), scene.params)
    with pytest.raises(InfeasibleError, match="start"):
        build_problem(scenario("straight", obstacles=(Obstacle(0.02, 0.0, 0.05),)), scene.params)


def test_mode_sequence_turns_the_slider_with_both_faces_back_to_its_start():
    task = scenario("mode_sequence")
    scene = task.scene()
    plan = plan_push(task, scene.params)
    assert plan.success, plan.status
    assert plan.stats["max_complementarity_residual"] <= 1e-6
    for ph in ("left", "top"):
        th = plan.x("x", ph)[:, 2]
        turn = th[-1] - th[0]  # clockwise, well inside the per-phase bounds (not pinned)
        assert -0.75 * np.pi + 0.1 < turn < -0.25 * np.pi - 0.1
        assert plan.durations[ph] > 0.5
    assert np.allclose(plan.x("x")[-1, :3], [0.0, 0.0, -np.pi], atol=1e-6)


def test_minimum_time_push_ends_near_the_speed_limit_not_stretched_by_smoothing():
    task = scenario("min_time")
    scene = task.scene()
    plan = plan_push(task, scene.params)
    assert plan.success, plan.status
    T = plan.duration
    # the pusher runs at its speed bound for most of the push: T is set by the limit
    ref = pusher_reference(plan, task, scene.params)
    speed = np.linalg.norm(np.diff(ref.pusher_xy, axis=0), axis=1) / np.diff(ref.t)
    assert np.median(speed) > 0.8 * task.v_max
    assert T < 20.0
    assert abs(plan.x("x")[-1, 2] - 1.5 * np.pi) < 1e-6


def test_random_tasks_are_seeded_and_keep_obstacles_off_start_and_goal():
    from tasks.pushing.scene import box_vertices, polygon_distance

    a, b = random_tasks(5, seed=3), random_tasks(5, seed=3)
    assert [t.goal for t in a] == [t.goal for t in b]
    assert [t.goal for t in random_tasks(5, seed=4)] != [t.goal for t in a]
    par = PushingScene().params
    for t in a:
        assert max(abs(t.goal[0]), abs(t.goal[1])) <= 0.3
        for pose in (t.start, t.goal):
            foot = box_vertices(pose, par.half_x, par.half_y)
            assert min(polygon_distance(foot, o.vertices()) for o in t.obstacles) >= 0.03


def test_first_random_tasks_solve_with_small_residual():
    for t in random_tasks(4, seed=0):
        plan = plan_push(t, t.scene().params)
        assert plan.success, (t.name, plan.status)
        assert plan.stats["max_complementarity_residual"] <= 1e-6
        assert np.allclose(plan.x("x")[-1, :3], t.goal, atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_solves_with_small_residual_and_clearance(name):
    from tasks.pushing.outputs import clearance

    task = scenario(name)
    scene = task.scene()
    plan = plan_push(task, scene.params)
    assert plan.success, plan.status
    assert plan.stats["max_complementarity_residual"] <= 1e-6
    ref = pusher_reference(plan, task, scene.params)
    if task.obstacles:
        assert clearance(ref, task, scene.params) >= 0.0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="open-loop pushing is unstable: see issue 4 report")
def test_corridor_push_replays_open_loop_within_3_cm_and_10_degrees():
    task = scenario("corridor")
    scene = task.scene()
    plan = _solve(task, scene)
    _, rep = replay(scene, pusher_reference(plan, task, scene.params))
    assert rep["final_position_error_m"] <= 0.03
    assert rep["final_heading_error_rad"] <= np.radians(10)
    assert rep["max_penetration_m"] == 0.0


def test_playback_html_contains_the_animated_slider_pusher_and_plan_ghost(tmp_path):
    from tasks.pushing.outputs import write_playback
    from toolkit.viz.session import read_html_commands

    task = scenario("straight", goal=(0.05, 0.0, 0.0), N=10, duration=1.0)
    scene = task.scene()
    plan = _solve(task, scene)
    ref = pusher_reference(plan, task, scene.params)
    rollout, _ = replay(scene, ref)
    html = write_playback(tmp_path / "playback.html", scene, ref, rollout)
    paths = " ".join(str(c.get("path", "")) for c in read_html_commands(html))
    kinds = {c.get("type") for c in read_html_commands(html)}
    assert "bodies/slider" in paths and "bodies/pusher" in paths
    assert "ghosts/plan" in paths
    assert "set_animation" in kinds
