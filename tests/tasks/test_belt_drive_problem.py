"""The keypoint routing problem: its plan, the plan's physics, and its MuJoCo validation."""

import casadi as ca
import numpy as np
import pytest

import tasks.belt_drive as belt_drive
from tasks.belt_drive.geometry import (
    audit_hands,
    belt_pulley_gap,
    flange_gap,
    rounded_cylinder_gap,
)
from tasks.belt_drive.keypoints import hand_path, keypoint_belt, keypoint_path
from tasks.belt_drive.problem import check_reach, phase_durations
from tasks.belt_drive.scenarios import NOMINAL, SCENARIOS
from tasks.belt_drive.tuning import DT_SCHEDULE, DURATION_RANGE, STRAND_MARGIN
from toolkit.errors import InfeasibleError, ProblemError
from toolkit.task import TaskProblem


@pytest.fixture(scope="module")
def nominal():
    model = belt_drive.load_model(NOMINAL)
    return model, belt_drive.plan(NOMINAL, model)


def test_keypoint_plan_solves_with_complementarity_and_defect_below_1e6_and_clears_the_pulleys(
    nominal,
):
    model, plan = nominal
    st = plan.stats
    assert plan.status == "solved"
    assert st["max_complementarity_residual"] <= 1e-6
    assert st["max_complementarity_product"] <= 1e-6
    assert st["max_dynamics_defect"] <= 1e-6
    assert st["max_constraint_violation"] <= 1e-6
    t, h = hand_path(plan)
    audit = audit_hands(model, t, h, factor=10)
    assert audit.factor >= 10 and audit.n_samples >= 10 * (len(t) - 1)
    assert audit.ok and audit.min_distance > 0.004
    # the grasped strand's middle goes from in front of pulley 2 over its flange to behind it
    lay = NOMINAL
    mid = keypoint_path(keypoint_belt(model), plan)[:, -1]
    top = lay.pulley_height + lay.flange_thickness
    above = np.linalg.norm(mid[:, :2] - [lay.x2, lay.y2], axis=1) < lay.r2 + lay.flange_extra
    assert mid[0, 0] < lay.x2 - lay.r2 and mid[-1, 0] > lay.x2 + lay.r2
    assert above.any() and mid[above, 2].min() > top + lay.vertex_radius
    assert np.all(h[:, :, 2] >= lay.vertex_radius - 1e-6)
    assert plan.meta["grasp_vertices"] == [5, NOMINAL.n_vertices - 5]


def test_subtask_one_ends_with_both_hands_above_pulley_twos_flange(nominal):
    model, plan = nominal
    p2 = model.pulleys[1]
    _, h = hand_path(plan)
    end_over = plan.grid["over"]
    top = model.table_z + p2.flange_top + model.vertex_radius + STRAND_MARGIN
    assert np.all(h[end_over, :, 2] >= top - 1e-6)
    assert np.all(h[-1, :, 2] < model.table_z + p2.flange_top)  # lowered again at the release


def test_strand_middle_clears_pulley_two_on_its_straight_way_between_the_coarse_nodes(nominal):
    model, plan = nominal
    p2, rv = model.pulleys[1], model.vertex_radius
    mid = keypoint_path(keypoint_belt(model), plan)[:, -1]
    n_over = plan.grid["over"]
    worst_over, worst_wrap = np.inf, np.inf
    for k in range(1, len(mid)):
        for f in np.linspace(0.0, 1.0, 21):  # the segment the MIDDLE_SAMPLES rows sample
            p = (1 - f) * mid[k] + f * mid[k - 1]
            if k <= n_over:
                a, c = p2.flange_radius + rv, p2.flange_top + rv
                g = float(rounded_cylinder_gap(p, p2.center, a, c, model.table_z))
                worst_over = min(worst_over, g)
            else:
                worst_wrap = min(worst_wrap, float(flange_gap(p, model, p2)))
    # sampled at quarters of each step: between them the clearance dips by millimetres at most
    assert worst_over > STRAND_MARGIN - 3e-3 and worst_wrap > -3e-3


def test_keypoint_plan_is_a_quasi_static_equilibrium_of_its_springs_and_contacts(nominal):
    """Recompute every free keypoint's force balance and the spring/contact laws from the plan."""
    model, plan = nominal
    belt = keypoint_belt(model)
    W = belt.force_unit
    P = keypoint_path(belt, plan)[1:]  # interval ends, where the forces act
    F = np.vstack([plan.y(f"f_el_{ph}", ph) for ph in plan.phases]) * W
    fz = np.vstack([plan.y(f"f_z_{ph}", ph) for ph in plan.phases]) * W
    fn = np.vstack([plan.y(f"f_n_{ph}", ph) for ph in plan.phases]) * W
    K = P.shape[1]
    d = np.roll(P, -1, axis=1) - P
    dist = np.linalg.norm(d, axis=2)
    u = d / dist[..., None]
    stretch = dist - belt.segment_length[None]
    # one-sided springs: a tension only where the segment is stretched by F / k
    assert np.all(F >= -1e-9)
    assert np.all(stretch <= F / belt.segment_stiffness[None] + 1e-6)
    taut = F > 1e-3
    assert taut.any()
    np.testing.assert_allclose(stretch[taut], (F / belt.segment_stiffness[None])[taut], atol=1e-6)
    # table contact: no penetration, force only on the table
    z = P[:, belt.free, 2] - NOMINAL.vertex_radius
    assert z.min() >= -1e-6
    assert np.all(fz[z > 1e-4] < 1e-3 * W)
    assert np.any(fz > 0.5 * W)
    # pulley contact: no penetration of the rounded cores
    x = ca.SX.sym("x", 3)
    normals = []
    for pulley in model.pulleys:
        g = belt_pulley_gap(x, model, pulley)
        normals.append(ca.Function("n", [x], [g, ca.gradient(g, x)]))
    # force balance of each free keypoint: springs + table + pulleys = weight
    spring = np.zeros_like(P)
    for s in range(K):
        spring[:, s] += F[:, s, None] * u[:, s]
        spring[:, (s + 1) % K] -= F[:, s, None] * u[:, s]
    worst = 0.0
    g0 = -model.compile().opt.gravity[2]  # MuJoCo's gravity [m/s^2]
    for i, j in enumerate(belt.free):
        res = spring[:, j].copy()
        res[:, 2] += fz[:, i] - belt.free_mass[i] * g0
        for k, p in enumerate(P[:, j]):
            for q, fun in enumerate(normals):
                g, n = fun(p)
                assert float(g) >= -1e-6
                n = np.asarray(n).ravel()
                res[k] += fn[k, 2 * i + q] * n / np.linalg.norm(n)
        worst = max(worst, float(np.abs(res).max()))
    assert worst <= 1e-6 * W
    # the keypoints carry the whole belt
    assert belt.mass.sum() == pytest.approx(NOMINAL.belt_mass)


def test_planned_hand_path_routes_the_belt_in_mujoco_and_it_transmits(nominal):
    model, plan = nominal
    rep = belt_drive.validate(plan, NOMINAL, model)
    assert rep["path_source"] == "plan"
    assert rep["on_both_pulleys"] and rep["stays_on"]
    assert min(rep["wrap_angle_deg"]) >= 120.0
    assert min(rep["wrap_angle_after_revolution_deg"]) >= 120.0
    assert abs(rep["transmission_ratio"] / (NOMINAL.r1 / NOMINAL.r2) - 1) <= 0.10
    assert rep["max_length_stretch"] <= 0.05
    assert rep["success"]


def test_nominal_routing_solves_on_the_coarse_grid_first(nominal):
    _, plan = nominal
    assert plan.stats["dt_s"] == DT_SCHEDULE[0] and len(plan.stats["attempts"]) == 1
    assert plan.stats["iterations"] == plan.stats["attempts"][0]["iterations"]
    for ph in plan.phases:  # the grid of the coarse step (free durations: h = T / N)
        assert plan.grid[ph] == max(4, round(_guesses()[ph] / DT_SCHEDULE[0]))


def test_a_routing_that_does_not_solve_is_tried_on_the_finer_grids_and_the_attempts_add_up(
    nominal,
):
    model, _ = nominal
    plan = belt_drive.plan(NOMINAL, model, max_iter=3)
    att = plan.stats["attempts"]
    assert [a["dt_s"] for a in att] == list(DT_SCHEDULE) and plan.status != "solved"
    assert all(a["status"] != "solved" for a in att)
    assert plan.stats["iterations"] == sum(a["iterations"] for a in att) > 0
    assert plan.stats["solve_time_s"] == pytest.approx(sum(a["solve_time_s"] for a in att))
    assert plan.stats["dt_s"] == DT_SCHEDULE[-1]
    assert plan.grid["over"] == max(4, round(_guesses()["over"] / DT_SCHEDULE[-1]))


def test_build_gives_a_task_problem_and_refuses_a_model_of_another_scenario(nominal):
    model, _ = nominal
    with pytest.raises(ProblemError, match="not loaded for scenario"):
        belt_drive.build(SCENARIOS["far"], model)
    tp = belt_drive.build_stage(NOMINAL, model, belt_drive.RoutingStage(max_iter=7))
    assert isinstance(tp, TaskProblem)
    assert tp.solve_options.ipopt["max_iter"] == 7
    assert set(tp.guess["phases"]) == {"over", "wrap"}
    assert all(ph.free_duration for ph in tp.problem.phases)
    with pytest.raises(ProblemError, match="unknown guess"):
        belt_drive.build_stage(NOMINAL, model, belt_drive.RoutingStage(guess="nope"))


def test_nominal_plan_comes_from_the_geometric_guess_with_free_durations_within_bounds(nominal):
    _, plan = nominal
    assert plan.meta["guess"] == "geometry"
    guesses = _guesses()
    for ph in plan.phases:
        lo, hi = (r * guesses[ph] for r in DURATION_RANGE)
        assert lo - 1e-6 <= plan.durations[ph] <= hi + 1e-6


def test_too_far_layout_raises_infeasible_before_planning(nominal):
    model, _ = nominal
    far = belt_drive.load_model(SCENARIOS["too_far"])
    with pytest.raises(InfeasibleError, match="pulleys too far apart"):
        check_reach(far)
    with pytest.raises(InfeasibleError, match="pulleys too far apart"):
        belt_drive.plan(SCENARIOS["too_far"], far)
    check_reach(model)


def _guesses() -> dict:
    model = belt_drive.load_model(NOMINAL)
    T = phase_durations(model, keypoint_belt(model))
    return dict(zip(("over", "wrap"), T, strict=True))


@pytest.mark.slow
def test_nominal_plan_from_the_mujoco_trace_still_solves_and_routes_the_belt():
    model = belt_drive.load_model(NOMINAL)
    plan = belt_drive.plan(NOMINAL, model, guess="mujoco_trace")
    assert plan.status == "solved" and plan.meta["guess"] == "mujoco_trace"
    assert belt_drive.validate(plan, NOMINAL, model)["success"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["near", "far"])
def test_planned_routing_works_with_pulley_two_moved_two_centimetres(name):
    scen = SCENARIOS[name]
    model = belt_drive.load_model(scen)
    plan = belt_drive.plan(scen, model)
    assert plan.status == "solved"
    assert plan.stats["max_complementarity_residual"] <= 1e-6
    rep = belt_drive.validate(plan, scen, model)
    assert rep["success"], rep


@pytest.mark.parametrize("dt", [0.0, -0.1, float("nan"), "0.2"])
def test_a_routing_stage_refuses_a_grid_step_that_is_not_a_positive_number(dt):
    with pytest.raises(ProblemError, match="grid step dt must be > 0"):
        belt_drive.RoutingStage(dt=dt)
