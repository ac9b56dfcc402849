"""The panda pushes the slider: its model against Pinocchio and MuJoCo, plans run in MuJoCo."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import mujoco
import numpy as np
import pinocchio as pin
import pytest

import tasks.arm_pushing as ap
from tasks.arm_pushing.clearance import (
    ClearancePair,
    add_clearance_rows,
    distances,
    geom_placements,
    linearise,
)
from tasks.arm_pushing.control import closed_loop_defaults
from tasks.arm_pushing.model import TIP_SITE
from tasks.arm_pushing.validate import audit, run_closed_loop, run_open_loop
from tasks.pushing import Mismatch
from toolkit.errors import InfeasibleError
from toolkit.problem import Problem

UNTIMED = closed_loop_defaults().changed(time_budget_s=None)


@pytest.fixture(scope="module")
def corridor_model():
    return ap.load_model(ap.SCENARIOS["corridor"])


def test_the_arms_casadi_fk_jacobian_and_rnea_match_pinocchio_and_mujoco(corridor_model):
    m = corridor_model
    robot = m.robot
    data = robot.model.createData()
    md = mujoco.MjData(m.model)
    site = mujoco.mj_name2id(m.model, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE)
    fid = robot.frame_id(TIP_SITE)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(m.q_lo, m.q_hi)
        v, a = rng.normal(size=7), rng.normal(size=7)
        pin.framesForwardKinematics(robot.model, data, q)
        assert np.abs(robot.frame_position(TIP_SITE, q) - data.oMf[fid].translation).max() < 1e-12
        J = pin.computeFrameJacobian(robot.model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        assert np.abs(robot.frame_jacobian(TIP_SITE, q) - J).max() < 1e-12
        tau = pin.rnea(robot.model, data, q, v, a) + robot.model.damping * v
        assert np.abs(robot.rnea(q, v, a) - tau).max() < 1e-9
        md.qpos[:] = 0.0
        md.qpos[m.model.jnt_qposadr[m.model.joint(m.joints[0]).id] :][:7] = q
        mujoco.mj_kinematics(m.model, md)
        assert np.abs(md.site_xpos[site] - robot.frame_position(TIP_SITE, q)).max() < 1e-12


def test_coal_distances_of_the_arm_agree_with_mujocos_and_the_rows_with_their_gradient(
    corridor_model,
):
    m = corridor_model
    sc = ap.SCENARIOS["corridor"]
    q0 = ap.problem.initial_configuration(sc, m)
    qs = q0 + np.random.default_rng(0).normal(scale=0.05, size=(4, 7))
    pairs = [ClearancePair(b, "obstacle_1") for b in ("panda_leftfinger_3", "tool_rod",
                                                        "panda_link6_0")]  # fmt: skip
    coal_d = distances(m, qs, np.zeros((4, 3)), pairs)
    md = mujoco.MjData(m.model)
    adr = m.model.jnt_qposadr[m.model.joint(m.joints[0]).id]
    ft = np.zeros(6)
    for k, q in enumerate(qs):
        md.qpos[adr : adr + 7] = q
        mujoco.mj_kinematics(m.model, md)
        for p in pairs:
            g1, g2 = m.geom_ids([p.body, p.other])
            d_mj = mujoco.mj_geomDistance(m.model, md, g1, g2, 1.0, ft)
            assert abs(d_mj - coal_d[p][k]) < 2e-4  # both on the convex hulls
    # the linearised row equals Coal's distance at its point and moves with its gradient
    prob = Problem("rows")
    q = prob.state("q", 7)
    xs = prob.state("x", 4)
    add_clearance_rows(prob, prob.phase("p", N=1, duration=1.0), m, pairs, geom_placements(m, q),
                       xs, 0.0)  # fmt: skip
    sig = linearise(m, pairs, qs[:1], np.zeros((1, 3)), 1.0)
    rows = ca.vertcat(*[c[0] for c in prob.phases[0].constraints])
    syms = [prob.blocks[f"lin_{i}"].sym for i in range(len(pairs))]
    margin = prob.blocks["clearance_margin"].sym
    f = ca.Function("rows", [q, xs, margin, *syms], [rows, ca.jacobian(rows, q)])
    val, jac = f(qs[0], np.zeros(4), 0.0, *[s[0] for s in sig.values()])
    assert np.allclose(np.array(val).ravel(), [coal_d[p][0] for p in pairs], atol=1e-9)
    h = 1e-6
    for j in range(7):
        e = np.zeros(7)
        e[j] = h
        dp = distances(m, np.array([qs[0] + e, qs[0] - e]), np.zeros((2, 3)), pairs)
        fd = [(dp[p][0] - dp[p][1]) / (2 * h) for p in pairs]
        assert np.allclose(np.array(jac)[:, j], fd, atol=1e-5)


def test_goals_outside_the_reach_or_inside_an_obstacle_are_refused_with_the_reason(
    corridor_model,
):
    with pytest.raises(InfeasibleError, match="from the arm's base axis"):
        ap.build(ap.scenario("free", goal=(0.6, 0.5, 0.0)), ap.load_model(ap.SCENARIOS["free"]))
    with pytest.raises(InfeasibleError, match="bearing"):
        ap.check_reachable(ap.scenario("free", goal=(-0.55, 0.55, 0.0)))
    with pytest.raises(InfeasibleError, match="obstacle"):
        ap.build(ap.scenario("corridor", goal=(0.5, 0.62, 0.0)), corridor_model)


@pytest.fixture(scope="module")
def short_push():
    sc = replace(ap.SCENARIOS["free"], name="short", goal=(0.12, 0.04, 0.0), duration=3.0, N=15)
    m = ap.load_model(sc)
    return sc, m, ap.plan(sc, m)


def test_a_short_push_plans_in_joint_space_and_runs_in_mujoco_open_and_closed_loop(short_push):
    sc, m, plan = short_push
    assert plan.success, plan.status
    x, q = plan.x("x"), plan.x("q")
    assert np.abs(x[-1, :3] - sc.absolute_goal()).max() < 1e-6
    tips = np.array([m.robot.frame_position(TIP_SITE, qk) for qk in q[1:]])
    assert np.abs(tips[:, 2] - m.tip_height).max() < 1e-6  # tip at the slider's mid-height
    assert np.all(q >= m.q_lo - 1e-9) and np.all(q <= m.q_hi + 1e-9)
    assert plan.stats["max_planned_torque_ratio"] < 1.0
    check = audit(plan, sc, m)
    assert check["passed"] and check["min_clearance_m"] > 0
    _, ol = run_open_loop(plan, sc, m)
    assert ol["arm_collisions"] == 0 and ol["max_joint_limit_violation_rad"] == 0.0
    assert ol["max_torque_ratio"] < 1.0
    _, cl, _ = run_closed_loop(plan, sc, m, UNTIMED)
    assert cl["final_position_error_m"] < 0.01 and cl["final_heading_error_rad"] < np.radians(3)
    assert cl["arm_collisions"] == 0 and cl["max_torque_ratio"] < 1.0
    assert cl["replans"] > 5 and cl["replans_arm_unsafe"] == 0


def test_a_noisy_late_mismatched_short_push_stays_near_target_and_reports_the_conditions(
    short_push,
):
    from tasks.arm_pushing.cli import parse
    from tasks.pushing.request import conditions

    sc, m, plan = short_push
    args = parse(["--pose-noise", "0.002", "0.02", "--latency", "0.05", "--friction-scale",
                  "0.8", "--mass-scale", "1.2", "--seed", "3"])  # fmt: skip
    sensing, world = conditions(args)
    opt = replace(UNTIMED, sensing=sensing)
    _, cl, ctrl = run_closed_loop(plan, sc, m, opt, world)
    assert cl["pose_noise"] == [0.002, 0.02] and cl["latency_s"] == 0.05 and cl["seed"] == 3
    assert cl["friction_scale"] == 0.8 and cl["mass_scale"] == 1.2
    assert cl["warm_start"] == "shifted"  # the arm's choice when the options leave it open
    assert cl["estimator"] == "ekf" and cl["measurement_rms_error_m"] > 0.001
    # the filter beats the raw camera, and the push still ends near its goal
    assert cl["estimate_rms_error_m"] < cl["measurement_rms_error_m"]
    assert cl["final_position_error_m"] < 0.02 and cl["final_heading_error_rad"] < np.radians(5)
    assert cl["arm_collisions"] == 0 and cl["max_torque_ratio"] < 1.0
    # MuJoCo's slider was the mismatched one, the planner kept its own numbers
    assert ctrl.mpc.params.mass == pytest.approx(m.params.mass)
    from tasks.arm_pushing.sim import mismatched
    from tasks.pushing.model import read_slider_params

    real = read_slider_params(mismatched(m, Mismatch(0.8, 1.2)).model)
    assert real.mass == pytest.approx(1.2 * m.params.mass)
    assert real.mu_ground == pytest.approx(0.8 * m.params.mu_ground)
    assert real.mu_pusher == pytest.approx(0.8 * m.params.mu_pusher)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["free", "corridor"])
def test_the_free_push_and_the_corridor_end_within_1_cm_and_3_degrees_in_closed_loop(name):
    sc = ap.SCENARIOS[name]
    m = ap.load_model(sc)
    plan = ap.plan(sc, m)
    assert plan.success and audit(plan, sc, m)["passed"]
    _, cl, _ = run_closed_loop(plan, sc, m, UNTIMED)
    assert cl["final_position_error_m"] < 0.01 and cl["final_heading_error_rad"] < np.radians(3)
    assert cl["arm_collisions"] == 0 and cl["max_joint_limit_violation_rad"] == 0.0
    assert cl["max_torque_ratio"] <= 1.0 and cl["max_penetration_m"] < 1e-3


@pytest.mark.slow
def test_the_mode_sequence_carries_the_tool_round_the_corner_and_ends_on_target():
    sc = ap.SCENARIOS["mode_sequence"]
    m = ap.load_model(sc)
    plan = ap.plan(sc, m)
    assert plan.success and plan.stats["relocation_clearance_m"] > -1e-3
    assert audit(plan, sc, m)["passed"]
    _, cl, _ = run_closed_loop(plan, sc, m, UNTIMED)
    assert cl["final_position_error_m"] < 0.01 and cl["final_heading_error_rad"] < np.radians(3)
    assert cl["arm_collisions"] == 0 and cl["max_torque_ratio"] <= 1.0


@pytest.mark.slow
def test_without_link_clearances_the_forearm_hits_the_post_and_with_them_it_does_not():
    sc = ap.SCENARIOS["link_obstacle"]
    m = ap.load_model(sc)
    bare = ap.plan(ap.scenario("link_obstacle", link_clearance=False), m)
    assert bare.success
    assert audit(bare, sc, m)["clearance"]["min_clearance_m"] < -0.01
    _, ol = run_open_loop(bare, sc, m)
    assert ol["arm_collisions"] > 0 and ol["min_link_clearance_m"] < 0
    safe = ap.plan(sc, m)
    assert safe.success and audit(safe, sc, m)["passed"]
    _, ol = run_open_loop(safe, sc, m)
    assert ol["arm_collisions"] == 0 and ol["min_link_clearance_m"] > 0


def test_the_runner_refuses_an_unreachable_goal_and_a_bad_obstacle_with_one_line_exit_2(
    tmp_path, capsys
):
    from tasks.arm_pushing.cli import main

    assert main(["--goal", "0.6", "0.5", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: goal") and "base axis" in err[0]
    assert main(["--obstacle", "0.1", "0.1", "-1", "--out", str(tmp_path)]) == 2
    assert "HALF_SIZE > 0" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # nothing written for a refused request


def test_the_runner_refuses_bad_condition_flags_with_one_line_naming_the_flag(tmp_path, capsys):
    from tasks.arm_pushing.cli import main

    for flags, flag in ((["--latency", "-1"], "--latency"),
                        (["--pose-noise", "0.001", "nan"], "--pose-noise"),
                        (["--friction-scale", "0"], "--friction-scale")):  # fmt: skip
        assert main([*flags, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: ") and flag in err[0]
    assert not any(tmp_path.iterdir())


@pytest.mark.slow
def test_the_link_obstacle_closed_loop_keeps_the_forearm_clear_of_the_post_and_ends_on_target():
    sc = ap.SCENARIOS["link_obstacle"]
    m = ap.load_model(sc)
    plan = ap.plan(sc, m)
    assert plan.success and audit(plan, sc, m)["passed"]
    _, cl, _ = run_closed_loop(plan, sc, m, UNTIMED)
    assert cl["arm_collisions"] == 0 and cl["min_link_clearance_m"] > 0
    assert cl["replans_arm_unsafe"] == 0 and cl["replan_arm_min_clearance_m"] > 0
    assert cl["final_position_error_m"] < 0.01 and cl["final_heading_error_rad"] < np.radians(3)


def test_the_polytopes_of_the_arm_geoms_give_coals_distance_exactly_or_a_lower_bound(
    corridor_model,
):
    from tasks.arm_pushing.clearance import arm_bodies
    from tasks.arm_pushing.polytope import _SIGNS, geom_polytope
    from toolkit.geometry.distance import distance_request, query
    from toolkit.geometry.polytope import kkt_point

    m = corridor_model
    ob = m.obstacles[0]
    V2 = (_SIGNS * np.asarray(ob.shape.halfSide)) @ ob.rotation.T
    rng = np.random.default_rng(1)
    req, exact, bounded = distance_request(1e-8), 0, 0
    for _ in range(4):
        q = rng.uniform(m.q_lo, m.q_hi)
        for b in arm_bodies(m):
            P, R = b.pose_numeric(q)
            d = query(b.shape, P, R, ob.shape, ob.position, ob.rotation, req).distance
            local, radius = geom_polytope(b.shape)
            if d <= 1e-3:
                continue  # the QP distance is 0 in overlap
            kkt = kkt_point(local @ R.T + P - ob.position, V2)
            d_poly = float(np.sqrt(kkt["dsq"][0])) - radius
            if type(b.shape).__name__ in ("Sphere", "Capsule", "Box"):
                assert d_poly == pytest.approx(d, abs=1e-6)
                exact += 1
            else:  # a link's mesh by its bounding box: never farther than the mesh
                assert d_poly <= d + 1e-9
                bounded += 1
    assert exact > 10 and bounded > 10


def test_a_variant_name_from_the_command_line_becomes_a_valid_casadi_function_name():
    import re

    sc = replace(ap.SCENARIOS["free"], name="free-goal_0.12_0.04_0-obstacles_1")
    name = ap.push_task(sc).name
    assert re.fullmatch(r"[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*", name), name
    x = ca.SX.sym("x")
    assert ca.Function(f"{name}_ipopt", [x], [x**2]).n_in() == 1  # casadi accepts it
