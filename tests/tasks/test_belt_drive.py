import warnings

import mujoco
import numpy as np
import pytest
from tasks.models import path as model_path

from tasks.belt_drive.identify import stretch_test
from tasks.belt_drive.scene import LAYOUTS, NOMINAL, get_layout, scene_xml
from tasks.belt_drive.sim import replay_gripper_path, spread_routing_path
from toolkit.errors import DataError, InfeasibleError, ProblemError


def test_scene_file_is_the_generated_nominal_scene_and_steps_without_warnings():
    with open(model_path("belt_drive")) as fh:
        assert fh.read() == scene_xml(NOMINAL)
    model = mujoco.MjModel.from_xml_path(str(model_path("belt_drive")))
    data = mujoco.MjData(model)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(500):
            mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))
    assert all(w.lastinfo == 0 and w.number == 0 for w in data.warning)
    assert model.flex_vertnum[0] == NOMINAL.n_vertices


def test_stretch_test_recovers_the_belt_length_and_a_linear_stiffness():
    par = stretch_test(NOMINAL, n_keypoints=8)
    assert par.belt_length == pytest.approx(NOMINAL.belt_length, rel=0.01)
    assert par.fit_rms_strain < 1e-3
    assert par.stiffness == pytest.approx(par.axial_stiffness / par.rest_length)
    assert par.mass == pytest.approx(NOMINAL.belt_mass / 8)
    assert par.damping > 0


def test_scripted_two_hand_routing_puts_the_belt_on_both_pulleys_and_it_transmits():
    lay = get_layout("nominal")
    ts, ps, release, grasp = spread_routing_path(lay)
    rep = replay_gripper_path(lay, ts, ps, release, grasp)
    assert rep.on_both_pulleys and rep.stays_on
    assert min(rep.wrap_angle_deg) >= 120.0
    assert rep.transmission_ratio > 0
    assert abs(rep.transmission_ratio / rep.expected_ratio - 1) <= 0.10
    assert rep.max_length_stretch <= 0.05
    assert rep.success


@pytest.mark.slow
@pytest.mark.parametrize("name", ["near", "far"])
def test_scripted_routing_works_with_pulley_two_moved_two_centimetres(name):
    lay = get_layout(name)
    ts, ps, release, grasp = spread_routing_path(lay)
    rep = replay_gripper_path(lay, ts, ps, release, grasp)
    assert rep.success, rep


def test_too_far_layout_is_reported_out_of_reach_by_the_replay():
    lay = get_layout("too_far")
    ts, ps, release, grasp = spread_routing_path(lay)
    rep = replay_gripper_path(lay, ts, ps, release, grasp, revolutions=0.25)
    assert not rep.success
    assert rep.max_length_stretch > 0.05


def test_too_far_layout_raises_infeasible_before_planning():
    from tasks.belt_drive.problem import check_reach

    lay = get_layout("too_far")
    with pytest.raises(InfeasibleError, match="too far"):
        check_reach(lay, stretch_test(lay, 8))
    check_reach(NOMINAL, stretch_test(NOMINAL, 8))


def test_bad_inputs_raise_toolkit_errors():
    with pytest.raises(ProblemError):
        get_layout("nope")
    with pytest.raises(ProblemError):
        scene_xml(NOMINAL, grasp_vertices=(NOMINAL.n_vertices,))
    ts = np.array([0.0, 1.0])
    with pytest.raises(DataError):
        replay_gripper_path(NOMINAL, ts, np.zeros((2, 3)) + 1.0, 0.5)
    assert set(LAYOUTS) >= {"nominal", "near", "far", "too_far"}


# ---------------------------------------------------------------- the keypoint plan


def _plan(name):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
    from plan_belt_drive import solve_options

    from tasks.belt_drive.problem import build
    from toolkit.solve import solve

    task = build(get_layout(name))
    plan = solve(task.problem, solve_options(), guess=task.guess, signals=task.signals)
    return task, plan


@pytest.fixture(scope="module")
def nominal_plan():
    return _plan("nominal")


def _replay_plan(task, plan):
    from tasks.belt_drive.problem import hand_path

    t, h = hand_path(plan)
    rel = float(t[-1])
    t = np.append(t, rel + 0.2)
    h = np.concatenate([h, h[-1:]])
    return replay_gripper_path(task.layout, t, h, rel, task.grasp_vertices)


def test_keypoint_plan_solves_with_complementarity_and_defect_below_1e6_and_clears_the_pulleys(
    nominal_plan,
):
    from tasks.belt_drive.problem import audit_hands, hand_path, keypoint_path

    task, plan = nominal_plan
    st = plan.stats
    assert plan.status == "solved"
    assert st["max_complementarity_residual"] <= 1e-6
    assert st["max_complementarity_product"] <= 1e-6
    assert st["max_dynamics_defect"] <= 1e-6
    assert st["max_constraint_violation"] <= 1e-6
    t, h = hand_path(plan)
    audit = audit_hands(task.layout, t, h, factor=10)
    assert audit.factor >= 10 and audit.n_samples >= 10 * (len(t) - 1)
    assert audit.ok and audit.min_distance > 0.004
    # the grasped strand's middle goes from in front of pulley 2 over its flange to behind it
    lay = task.layout
    mid = keypoint_path(task, plan)[:, -1]
    top = lay.pulley_height + lay.flange_thickness
    above = np.linalg.norm(mid[:, :2] - lay.pulley2_xy, axis=1) < lay.r2 + lay.flange_extra
    assert mid[0, 0] < lay.x2 - lay.r2 and mid[-1, 0] > lay.x2 + lay.r2
    assert above.any() and mid[above, 2].min() > top + lay.vertex_radius
    assert np.all(h[:, :, 2] >= lay.vertex_radius - 1e-6)


def test_keypoint_plan_is_a_quasi_static_equilibrium_of_its_springs_and_contacts(nominal_plan):
    """Recompute every free keypoint's force balance and the spring/contact laws from the plan."""
    from tasks.belt_drive.problem import G, keypoint_path

    task, plan = nominal_plan
    lay = task.layout
    W = task.force_unit
    P = keypoint_path(task, plan)[1:]  # interval ends, where the forces act
    F = np.vstack([plan.y(f"f_el_{ph}", ph) for ph in plan.phases]) * W
    fz = np.vstack([plan.y(f"f_z_{ph}", ph) for ph in plan.phases]) * W
    fn = np.vstack([plan.y(f"f_n_{ph}", ph) for ph in plan.phases]) * W
    K = P.shape[1]
    d = np.roll(P, -1, axis=1) - P
    dist = np.linalg.norm(d, axis=2)
    u = d / dist[..., None]
    stretch = dist - task.segment_length[None]
    # one-sided springs: a tension only where the segment is stretched by F / k
    assert np.all(F >= -1e-9)
    assert np.all(stretch <= F / task.segment_stiffness[None] + 1e-6)
    taut = F > 1e-3
    assert taut.any()
    np.testing.assert_allclose(stretch[taut], (F / task.segment_stiffness[None])[taut], atol=1e-6)
    # table contact: no penetration, force only on the table
    z = P[:, task.free, 2] - lay.vertex_radius
    assert z.min() >= -1e-6
    assert np.all(fz[z > 1e-4] < 1e-3 * W)
    assert np.any(fz > 0.5 * W)
    # pulley contact: no penetration of the rounded cores
    import casadi as ca

    from tasks.belt_drive.problem import _shapes, rounded_cylinder_gap

    x = ca.SX.sym("x", 3)
    pulleys, top = _shapes(lay)
    normals = []
    for cxy, _, r in pulleys:
        g = rounded_cylinder_gap(x, cxy, r + lay.vertex_radius, top + lay.vertex_radius)
        normals.append(ca.Function("n", [x], [g, ca.gradient(g, x)]))
    # force balance of each free keypoint: springs + table + pulleys = weight
    spring = np.zeros_like(P)
    for s in range(K):
        spring[:, s] += F[:, s, None] * u[:, s]
        spring[:, (s + 1) % K] -= F[:, s, None] * u[:, s]
    worst = 0.0
    for i, j in enumerate(task.free):
        res = spring[:, j].copy()
        res[:, 2] += fz[:, i] - task.keypoint_mass[i] * G
        for k, p in enumerate(P[:, j]):
            for q, fun in enumerate(normals):
                g, n = fun(p)
                assert float(g) >= -1e-6
                n = np.asarray(n).ravel()
                res[k] += fn[k, 2 * i + q] * n / np.linalg.norm(n)
        worst = max(worst, float(np.abs(res).max()))
    assert worst <= 1e-6 * W


def test_planned_hand_path_routes_the_belt_in_mujoco_and_it_transmits(nominal_plan):
    task, plan = nominal_plan
    rep = _replay_plan(task, plan)
    assert rep.on_both_pulleys and rep.stays_on
    assert min(rep.wrap_angle_deg) >= 120.0
    assert min(rep.wrap_angle_after_revolution_deg) >= 120.0
    assert abs(rep.transmission_ratio / rep.expected_ratio - 1) <= 0.10
    assert rep.max_length_stretch <= 0.05
    assert rep.success


@pytest.mark.slow
@pytest.mark.parametrize("name", ["near", "far"])
def test_planned_routing_works_with_pulley_two_moved_two_centimetres(name):
    task, plan = _plan(name)
    assert plan.status == "solved"
    assert plan.stats["max_complementarity_residual"] <= 1e-6
    rep = _replay_plan(task, plan)
    assert rep.success, rep


def test_hand_obstacles_keep_the_hand_sphere_clear_of_the_pulleys_as_coal_measures():
    """Points the smooth hand constraint accepts are >= ~HAND_MARGIN from the Coal cylinders."""
    import casadi as ca

    from tasks.belt_drive.problem import (
        HAND_EXPONENT,
        HAND_MARGIN,
        HAND_RADIUS,
        pulley_obstacles,
        rounded_cylinder_gap,
    )
    from toolkit.geometry.distance import query
    from toolkit.geometry.shapes import sphere

    lay = NOMINAL
    top = lay.pulley_height + lay.flange_thickness
    x = ca.SX.sym("x", 3)
    infl = HAND_RADIUS + HAND_MARGIN
    gap = ca.Function(
        "g", [x], [rounded_cylinder_gap(x, lay.pulley2_xy, lay.r2 + lay.flange_extra + infl,
                                        top + infl, n=HAND_EXPONENT)]
    )  # fmt: skip
    obs = [o for o in pulley_obstacles(lay) if o.name.startswith("pulley2")]
    rng = np.random.default_rng(0)
    pts = np.c_[lay.x2 + rng.uniform(-0.08, 0.08, (4000, 2)), rng.uniform(0.0, 0.08, 4000)]
    pts[:, 1] -= lay.x2
    accepted, clear = [], []
    for p in pts:
        if float(gap(p)) >= 0.0:
            d = min(
                query(sphere(HAND_RADIUS), p, np.eye(3), o.shape, o.position, o.rotation).distance
                for o in obs
            )
            accepted.append(p)
            clear.append(d)
    assert len(accepted) > 1000
    assert min(clear) >= HAND_MARGIN - 1e-4


def test_too_far_layout_gives_a_clear_infeasibility_report_from_the_script(tmp_path):
    import json
    import sys
    from pathlib import Path

    from tasks.belt_drive.problem import build

    with pytest.raises(InfeasibleError, match="pulleys too far apart"):
        build(get_layout("too_far"))
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
    from plan_belt_drive import main

    assert main(["--layout", "too_far", "--out", str(tmp_path)]) == 2
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["status"] == "infeasible" and "too far" in rep["message"]
    assert rep["sim"] is None
    assert not (tmp_path / "plan.npz").exists()


@pytest.mark.slow
def test_script_writes_plan_report_playback_and_plots_for_the_planned_nominal_routing(tmp_path):
    import json
    import sys
    from pathlib import Path

    from toolkit.plan import Plan
    from toolkit.viz import read_html_commands

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
    from plan_belt_drive import main

    assert main(["--layout", "nominal", "--out", str(tmp_path)]) == 0
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["task"] == "belt_drive" and rep["scenario"] == "nominal"
    assert rep["status"] == "solved" and rep["accepted"]
    assert rep["max_complementarity_residual"] <= 1e-6 and rep["max_dynamics_defect"] <= 1e-6
    assert rep["min_clearance_m"] > 0 and rep["homotopy_steps"] >= 1 and rep["iterations"] > 0
    sim = rep["sim"]
    assert sim["path_source"] == "plan" and sim["success"] and sim["on_both_pulleys"]
    assert min(sim["wrap_angle_deg"]) >= 120
    assert abs(sim["transmission_ratio"] / sim["expected_ratio"] - 1) <= 0.10
    plan = Plan.load(tmp_path / "plan.npz")
    assert plan.success and plan.x("hand_a").shape[1] == 3
    assert len(read_html_commands(tmp_path / "playback.html")) > 10
    assert (tmp_path / "plots.png").stat().st_size > 10_000
