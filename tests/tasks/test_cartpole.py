"""The cart-pole task through its contract: MJCF numbers, one dynamics against MuJoCo, plans."""

import casadi as ca
import mujoco
import numpy as np
import pytest

import tasks
from tasks import cartpole
from tasks.cartpole.dynamics import SoftWalls, mass_matrix_rhs, wall_terms
from tasks.cartpole.walls_scene import measure_wall_stiffness
from toolkit.complementarity import Homotopy
from toolkit.solve import SolveOptions, solve
from toolkit.task import check_task

#: REFERENCE.md: mc, mp [kg], l, lc [m], |u| [N], walls d [m], k [N/m]
REFERENCE = {
    "scene.xml": dict(mc=1.0, mp=1.0, l=0.75, lc=0.75, u_max=20.0, walls=None),
    "walls_lcs.xml": dict(mc=0.978, mp=0.411, l=0.6, lc=0.4267, u_max=20.0, walls=(0.35, 100.0)),
    "walls_light.xml": dict(mc=1.0, mp=0.1, l=0.5, lc=0.5, u_max=20.0, walls=(0.15, 10.0)),
}
BY_FILE = {sc.model: key for key, sc in cartpole.SCENARIOS.items() if not sc.min_time}


def _model(file):
    return cartpole.load_model(cartpole.SCENARIOS[BY_FILE[file]])


def test_the_package_follows_the_task_contract_with_the_benchmark_scenarios():
    check_task(cartpole)
    assert set(cartpole.SCENARIOS) == {"swing_up", "min_time", "soft_walls_lcs", "soft_walls_light"}


@pytest.mark.parametrize("file", sorted(REFERENCE))
def test_numbers_read_from_the_mjcf_are_the_reference_values(file):
    md, ref = _model(file), REFERENCE[file]
    p = md.params
    assert (p.mc, p.mp, p.l, p.com, p.I, p.u_max, p.g) == (
        ref["mc"], ref["mp"], ref["l"], ref["lc"], 0.0, ref["u_max"], 9.81
    )  # fmt: skip
    assert (None if md.walls is None else (md.walls.d, md.walls.k)) == ref["walls"]


@pytest.mark.parametrize("file", sorted(REFERENCE))
def test_a_push_on_the_hanging_cart_pole_accelerates_the_cart_at_force_over_cart_mass(file):
    md = _model(file)
    data = mujoco.MjData(md.mj)
    data.ctrl[0] = 2.0  # the pole's point mass follows the pivot: x'' = u / mc, theta'' = -x''/lc
    mujoco.mj_forward(md.mj, data)
    mc, lc = REFERENCE[file]["mc"], REFERENCE[file]["lc"]
    np.testing.assert_allclose(data.qacc, [2.0 / mc, -2.0 / mc / lc], rtol=1e-6)
    mujoco.mj_step(md.mj, data, nstep=50)
    assert np.all(np.isfinite(data.qpos)) and data.qpos[0] > 0


@pytest.mark.parametrize("file", sorted(REFERENCE))
def test_mass_matrix_and_forces_match_mujoco_in_numpy_and_casadi(file):
    md = _model(file)
    md.mj.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT  # the walls apart
    q, v, u = ca.SX.sym("q", 2), ca.SX.sym("v", 2), ca.SX.sym("u")
    f = ca.Function("f", [q, v, u], list(mass_matrix_rhs(q, v, u, md.params)))
    data, full = mujoco.MjData(md.mj), np.zeros((2, 2))
    rng = np.random.default_rng(2)
    for _ in range(10):
        data.qpos[:] = [rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)]
        data.qvel[:] = rng.uniform(-3, 3, 2)
        mujoco.mj_forward(md.mj, data)
        assert data.ncon == 0
        mujoco.mj_fullM(md.mj, data, full)
        rhs_mj = np.array([2.5, 0.0]) - data.qfrc_bias
        Mn, rn = mass_matrix_rhs(data.qpos, data.qvel, 2.5, md.params)
        Mc, rc = (np.array(a) for a in f(data.qpos, data.qvel, 2.5))
        # the cart's and the pole's 1e-9 kg m^2 MuJoCo inertia: the planner's point mass
        np.testing.assert_allclose(Mn, full, atol=2e-9)
        np.testing.assert_allclose(Mc, Mn, atol=1e-15)
        np.testing.assert_allclose(rn, rhs_mj, atol=1e-10)
        np.testing.assert_allclose(rc.ravel(), rn, atol=1e-12)


@pytest.mark.parametrize("file", ["walls_lcs.xml", "walls_light.xml"])
def test_wall_gaps_and_forces_match_mujocos_tip_site_and_jacobian(file):
    md = _model(file)
    data, jac = mujoco.MjData(md.mj), np.zeros((3, 2))
    lam = np.array([0.7, 0.2])
    for qpos in ([0.05, 0.3], [-0.1, -1.0], [0.2, 2.5]):
        data.qpos[:] = qpos
        mujoco.mj_kinematics(md.mj, data)
        mujoco.mj_comPos(md.mj, data)
        mujoco.mj_jacSite(md.mj, data, jac, None, md.mj.site("tip").id)
        gap, Q = wall_terms(np.array(qpos), lam, md.params, md.walls)
        x_tip = data.site("tip").xpos[0]
        np.testing.assert_allclose(gap, [md.walls.d - x_tip, x_tip + md.walls.d], atol=1e-12)
        np.testing.assert_allclose(Q, jac[0] * (lam[1] - lam[0]), atol=1e-12)


@pytest.mark.parametrize("file", ["walls_lcs.xml", "walls_light.xml"])
def test_mujocos_wall_force_is_the_stiffness_times_the_penetration(file):
    md = _model(file)
    pens, forces, slope = measure_wall_stiffness(md.mj)
    k = REFERENCE[file]["walls"][1]
    assert slope == pytest.approx(k, rel=2e-3)
    np.testing.assert_allclose(forces, k * pens, rtol=2e-3, atol=1e-3)


@pytest.fixture(scope="module")
def plans():
    out = {}
    for key, sc in cartpole.SCENARIOS.items():
        md = cartpole.load_model(sc)
        out[key] = (sc, md, cartpole.plan(sc, md))
    return out


@pytest.mark.parametrize("key", sorted(cartpole.SCENARIOS))
def test_every_scenario_solves_to_upright_at_rest_at_the_origin(plans, key):
    _, _, plan = plans[key]
    assert plan.status == "solved", plan.summary()
    assert plan.stats["max_dynamics_defect"] <= 1e-6
    assert plan.stats["max_bound_violation"] <= 1e-6
    if plan.stats["n_pairs"]:
        assert plan.stats["max_complementarity_residual"] <= 1e-6
        assert plan.stats["max_complementarity_product"] <= 1e-6
    np.testing.assert_allclose(plan.x("q")[-1], [0.0, np.pi], atol=1e-6)
    np.testing.assert_allclose(plan.x("v")[-1], [0.0, 0.0], atol=1e-6)


# Measured (TVLQR on the planned force, 1 ms control, MuJoCo): the first-order plans
# (dt 0.033 s) and MuJoCo part by 0.25-0.38 m/rad mid-swing with the force saturated; MuJoCo
# ends 0.03 m / 0.018 rad (swing-up), 0.27 m/s (minimum time), 0.06 m/s (lcs walls),
# 0.21 rad/s and 0.052 rad (light walls: MuJoCo's wall force differs from the planned spring
# by up to 0.6 N of 3.4 N over 45 intervals) from the plan's final state.
# (largest final state error, largest final angle error [rad])
FINAL = {
    "swing_up": (0.1, 0.03),
    "min_time": (0.35, 0.03),
    "soft_walls_lcs": (0.07, 0.03),
    "soft_walls_light": (0.25, 0.06),
}


@pytest.mark.parametrize("key", sorted(cartpole.SCENARIOS))
def test_mujoco_tracking_the_plan_ends_near_upright(plans, key):
    sc, md, plan = plans[key]
    rep = cartpole.validate(plan, sc, md)
    final, angle = FINAL[key]
    assert rep["final_state_error"] < final
    assert abs(rep["final_state"][1] - np.pi) < angle
    assert rep["max_position_error"] < 0.4
    assert rep["max_force"] <= 20.0
    if key == "soft_walls_light":  # the plan leans on the walls, MuJoCo does the same
        assert rep["contact_agrees"] and rep["contact_agreement"] > 0.9
        assert rep["planned_contact_intervals"] > 40 and rep["mujoco_contact_intervals"] > 40
        assert rep["max_force_error"] < 0.25 * rep["max_planned_force"]
    if key == "soft_walls_lcs":  # the tip grazes the walls 0.35 m away; MuJoCo, lagging, too
        assert rep["max_planned_force"] < 1e-6 and rep["contact_agreement"] > 0.9
        assert rep["mujoco_contact_intervals"] <= 8 and rep["max_mujoco_force"] < 5.0


def test_the_lcs_plan_reaches_the_walls_without_pushing_on_them(plans):
    sc, md, plan = plans["soft_walls_lcs"]
    q, d = plan.x("q")[1:], md.walls.d
    tip = q[:, 0] + md.params.l * np.sin(q[:, 1])
    assert np.abs(tip).max() == pytest.approx(d, abs=1e-6)  # both sides s = gap + λ/k vanish
    assert np.abs(tip).max() <= d + 1e-8 and plan.y("lam").max() < 1e-6
    np.testing.assert_allclose(plan.y("s"), np.column_stack([d - tip, tip + d]), atol=1e-7)


def test_planned_wall_forces_are_a_spring_acting_only_past_the_wall(plans):
    _, md, plan = plans["soft_walls_light"]
    data = mujoco.MjData(md.mj)
    tip = []
    for qpos in plan.x("q")[1:]:
        data.qpos[:] = qpos
        mujoco.mj_kinematics(md.mj, data)
        tip.append(data.site("tip").xpos[0])
    tip, d, k = np.array(tip), 0.15, 10.0
    gap = np.column_stack([d - tip, tip + d])
    lam = plan.y("lam")
    assert lam.max() > 1.0, "the walls should be used in this swing-up"
    touching = lam > 1e-4
    assert np.all(gap[touching] < 0), "force without penetration"
    assert np.all(lam[gap > 1e-4] < 1e-4), "force while clear of the wall"
    np.testing.assert_allclose(lam[touching], -k * gap[touching], rtol=1e-3, atol=1e-5)


def test_walled_swing_up_differs_from_the_free_one_where_the_walls_matter(plans):
    sc, md, walled = plans["soft_walls_light"]
    free = solve(cartpole.problem.swing_up_problem("free", md.params, sc.N, sc.N * sc.dt))
    assert free.success
    tip_free = free.x("q")[:, 0] + 0.5 * np.sin(free.x("q")[:, 1])
    assert np.abs(tip_free).max() > 0.15 + 0.05, "the free swing-up goes through the walls"
    assert np.abs(walled.x("q")[:, 1] - free.x("q")[:, 1]).max() > 0.1


def test_minimum_time_is_shorter_than_the_fixed_time_swing_up_and_inside_its_bounds(plans):
    sc, _, mt = plans["min_time"]
    T = mt.durations["swing"]
    assert sc.t_bounds[0] <= T <= sc.t_bounds[1]
    assert T < plans["swing_up"][2].duration - 0.5


def test_the_three_reformulations_solve_soft_walls_to_the_same_tolerance():
    sc = cartpole.SCENARIOS["soft_walls_light"]
    prob = cartpole.build(sc, cartpole.load_model(sc)).problem
    for ref in ("per_pair", "per_step", "penalty"):
        plan = solve(prob, SolveOptions(reformulation=ref))
        assert plan.success, (ref, plan.summary())
        assert plan.stats["max_complementarity_residual"] <= 1e-6, ref
        assert plan.stats["max_dynamics_defect"] <= 1e-6, ref
        assert plan.stats["homotopy_steps"] >= 2, ref


def test_a_walled_scenario_on_a_model_without_walls_is_refused():
    from toolkit.errors import ProblemError

    sc = cartpole.SCENARIOS["soft_walls_light"]
    with pytest.raises(ProblemError, match="needs walls"):
        cartpole.build(sc, cartpole.load_model(cartpole.SCENARIOS["swing_up"]))
    assert SoftWalls(0.1, 5.0).k == 5.0


@pytest.mark.slow
def test_the_default_reaches_below_the_floors_schedule_on_lcs_walls_at_n200_in_fewer_iterations():
    # the benchmark's MPCC floor: δ from 0.1 by x0.1 (88.70 here, the hand-written NLP 88.67)
    sc = tasks.scenario(cartpole, "soft_walls_lcs", N=200)
    tp = cartpole.build(sc, cartpole.load_model(sc))
    default = tp.solve()
    floor = solve(tp.problem, SolveOptions(homotopy=Homotopy(delta0=0.1, factor=0.1)))
    for plan in (default, floor):
        assert plan.success and plan.stats["max_complementarity_residual"] <= 1e-6
        assert plan.stats["max_dynamics_defect"] <= 1e-6
    assert default.stats["objective"] < 0.995 * floor.stats["objective"]
    assert default.stats["iterations"] < 0.6 * floor.stats["iterations"]
    assert default.stats["homotopy_steps"] == 4
