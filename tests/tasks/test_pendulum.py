"""The pendulum task through its contract: MJCF numbers, MuJoCo physics, plans tracked in MuJoCo."""

import casadi as ca
import mujoco
import numpy as np
import pytest

from tasks import pendulum
from toolkit.complementarity import Homotopy
from toolkit.control.feedback import LinearFeedback
from toolkit.errors import SimulationError
from toolkit.sim.tracking import track
from toolkit.solve import SolveOptions, Solver
from toolkit.task import check_task

#: REFERENCE.md: m [kg], l [m], damping [N m s/rad], |u| [N m], wall d [m], k [N/m]
REFERENCE = {
    "scene.xml": dict(m=1.0, l=1.0, damping=0.01, u_max=10.0, wall_d=None, wall_k=None),
    "walls.xml": dict(m=0.1, l=0.5, damping=0.01, u_max=10.0, wall_d=0.1, wall_k=1e5),
}


@pytest.fixture(scope="module")
def plans():
    out = {}
    for key, sc in pendulum.SCENARIOS.items():
        model = pendulum.load_model(sc)
        out[key] = (sc, model, pendulum.plan(sc, model))
    return out


def test_the_package_follows_the_task_contract_with_the_benchmark_scenarios():
    check_task(pendulum)
    assert set(pendulum.SCENARIOS) == {"swing_up", "min_time", "soft_walls"}


@pytest.mark.parametrize("key", sorted(pendulum.SCENARIOS))
def test_numbers_read_from_the_mjcf_are_the_reference_values(key):
    sc = pendulum.SCENARIOS[key]
    md = pendulum.load_model(sc)
    for name, value in REFERENCE[sc.model].items():
        assert getattr(md, name) == value, name
    assert md.g == 9.81


@pytest.mark.parametrize("file", sorted(REFERENCE))
def test_small_swings_in_mujoco_have_the_period_of_a_point_mass_pendulum(file):
    md = pendulum.load_model(pendulum.Scenario("t", model=file))
    data = mujoco.MjData(md.mj)
    data.qpos[0] = 0.05
    t, crossings, prev = 0.0, [], data.qpos[0]
    while len(crossings) < 5:
        mujoco.mj_step(md.mj, data)
        t += md.mj.opt.timestep
        if prev > 0 >= data.qpos[0]:
            crossings.append(t)
        prev = data.qpos[0]
    period = np.mean(np.diff(crossings))
    assert period == pytest.approx(2 * np.pi * np.sqrt(REFERENCE[file]["l"] / 9.81), rel=2e-3)


@pytest.mark.parametrize("key", ["swing_up", "soft_walls"])
def test_the_planned_dynamics_row_vanishes_on_mujocos_inverse_dynamics(key):
    sc = pendulum.SCENARIOS[key]
    md = pendulum.load_model(sc)
    prob = pendulum.build(sc, md).problem
    th, om, u = prob.blocks["theta"], prob.blocks["omega"], prob.blocks["u"]
    row = prob.phases[0].dae_rows[-1]
    syms = [th.sym, om.sym, om.der, u.sym]
    if "lam" in prob.blocks:
        row = ca.substitute(row, prob.blocks["lam"].sym, ca.DM.zeros(2))
    f = ca.Function("row", syms, [row])
    data = mujoco.MjData(md.mj)
    rng = np.random.default_rng(0)
    for _ in range(5):
        data.qpos[0], data.qvel[0], data.qacc[0] = rng.uniform(-3, 3, 3)
        data.qpos[0] = np.clip(data.qpos[0], -0.15, 0.15) if sc.walls else data.qpos[0]
        mujoco.mj_inverse(md.mj, data)  # qfrc_inverse: the torque that gives qacc
        tau = data.qfrc_inverse[0]
        assert abs(float(f(data.qpos[0], data.qvel[0], data.qacc[0], tau))) < 1e-7


def test_mujocos_wall_force_is_the_stiffness_times_the_penetration():
    md = pendulum.load_model(pendulum.SCENARIOS["soft_walls"])
    data = mujoco.MjData(md.mj)
    for depth in (1e-5, 1e-4, 1e-3):
        data.qpos[0] = np.pi - np.arcsin((0.1 + depth) / 0.5)  # tip past the right wall
        mujoco.mj_forward(md.mj, data)
        f6 = np.zeros(6)
        assert data.ncon == 1
        mujoco.mj_contactForce(md.mj, data, 0, f6)
        assert f6[0] == pytest.approx(1e5 * depth, rel=2e-3, abs=2e-3)


@pytest.mark.parametrize("key", sorted(pendulum.SCENARIOS))
def test_every_scenario_solves_to_upright_at_rest(plans, key):
    _, _, plan = plans[key]
    assert plan.status == "solved", plan.summary()
    assert plan.stats["max_dynamics_defect"] <= 1e-6
    assert plan.stats["max_bound_violation"] <= 1e-6
    if plan.stats["n_pairs"]:
        assert plan.stats["max_complementarity_residual"] <= 1e-6
    np.testing.assert_allclose([plan.x("theta")[-1, 0], plan.x("omega")[-1, 0]], [np.pi, 0],
                               atol=1e-6)  # fmt: skip


def test_the_minimum_time_swing_up_is_shorter_than_the_fixed_one_and_inside_its_bounds(plans):
    sc, _, plan = plans["min_time"]
    assert sc.t_bounds[0] < plan.duration < plans["swing_up"][2].duration - 5.0


# Measured (TVLQR on the planned torques, 1 ms control, MuJoCo): swing-up ends 7e-5 off
# upright; minimum time 0.07 rad/s (its torque is saturated, the feedback has no authority);
# soft walls 1e-9, MuJoCo lagging the first-order plan by up to 0.016 rad. The soft-wall plan
# balances without touching the walls (its tip starts 0.7 mm from the right one), and so
# does MuJoCo.
TRACKING = {"swing_up": (1e-3, 0.3), "min_time": (0.1, 0.05), "soft_walls": (1e-6, 0.03)}


@pytest.mark.parametrize("key", sorted(pendulum.SCENARIOS))
def test_mujoco_tracking_the_plan_ends_upright(plans, key):
    sc, md, plan = plans[key]
    rep = pendulum.validate(plan, sc, md)
    final, track = TRACKING[key]
    assert rep["final_state_error"] < final
    assert abs(rep["final_state"][0] - np.pi) < final
    assert rep["max_angle_error"] < track
    assert rep["max_torque"] <= 10.0
    if sc.walls:
        assert rep["planned_contact_intervals"] == 0 and rep["max_planned_force"] < 1e-4
        assert rep["mujoco_contact_intervals"] == 0 and rep["contact_agrees"]


def test_tracking_refuses_a_control_step_that_is_no_multiple_of_the_physics_step(plans):
    sc, md, plan = plans["swing_up"]
    fb = LinearFeedback(Solver(pendulum.build(sc, md).problem), plan, [1.0, 1.0], [1.0])
    with pytest.raises(SimulationError, match="no multiple"):
        track(md.mj, fb, plan.duration, control_dt=1.5e-3)


@pytest.fixture(scope="module")
def leaning(plans):
    """The soft-wall plan of the homotopy from δ0 = 1 (×0.1): a costlier local optimum that
    brushes the walls twice."""
    sc, md, _ = plans["soft_walls"]
    opts = SolveOptions(homotopy=Homotopy(delta0=1.0, factor=0.1))
    return Solver(pendulum.build(sc, md).problem, opts).solve()


def _gaps(md, plan):
    data, tip = mujoco.MjData(md.mj), []
    for th in plan.x("theta")[1:, 0]:
        data.qpos[0] = th
        mujoco.mj_kinematics(md.mj, data)
        tip.append(data.site("tip").xpos[0])
    tip = np.array(tip)
    return np.column_stack([md.wall_d - tip, md.wall_d + tip])


def test_the_default_plan_balances_clear_of_the_walls_at_less_cost_than_leaning_on_them(
    plans, leaning
):
    sc, md, plan = plans["soft_walls"]
    gap = _gaps(md, plan)
    assert md.wall_d - md.l * np.sin(sc.theta0) < 1e-3  # the tip starts by the right wall
    assert gap.min() >= -1e-8  # and never goes past either
    assert plan.y("lam").max() < 1e-4
    np.testing.assert_allclose(plan.y("s"), gap + plan.y("lam") / md.wall_k, atol=1e-9)
    assert leaning.success and leaning.y("lam").max() > 1.0
    assert plan.stats["objective"] < 0.5 * leaning.stats["objective"]


def test_planned_wall_forces_are_a_spring_acting_only_past_the_wall(plans, leaning):
    _, md, _ = plans["soft_walls"]
    gap, lam = _gaps(md, leaning), leaning.y("lam")
    touching = lam > 1e-4
    assert touching.any() and np.all(gap[touching] < 0)
    assert np.all(lam[gap > 1e-6] < 1e-4)
    np.testing.assert_allclose(lam[touching], -md.wall_k * gap[touching], rtol=1e-3, atol=1e-5)
