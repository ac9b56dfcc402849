"""Reach task: 3-link arm around two boxes, both obstacle formulations, MuJoCo replay."""

import json
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from tasks.reach import problem as reach
from toolkit.errors import ProblemError
from toolkit.geometry.audit import audit_plan
from toolkit.geometry.capsule_box import capsule_box_2d
from toolkit.geometry.distance import query
from toolkit.geometry.shapes import box, capsule, rot_z
from toolkit.viz.session import read_html_commands

ROOT = Path(__file__).resolve().parents[2]
FINAL_TOL = 0.01  # end effector vs B in MuJoCo at the plan's end [m] (implicit Euler, h = 50 ms)


@pytest.fixture(scope="module")
def setup():
    return reach.build("two_boxes")


def _solve(setup, formulation):
    return reach.solve(setup, formulation)[0]


@pytest.fixture(scope="module")
def sd_plan(setup):
    return _solve(setup, "signed_distance")


@pytest.fixture(scope="module")
def poly_plan(setup):
    return _solve(setup, "polytope")


def test_capsule_box_distance_equals_coal_in_separation_and_in_penetration():
    rng = np.random.default_rng(3)
    n_pen = 0
    for _ in range(300):
        a = rng.uniform(-0.4, 0.4, 2)
        b = a + rng.uniform(-0.4, 0.4, 2)
        c, th, h, r = (
            rng.uniform(-0.1, 0.1, 2),
            rng.uniform(-1, 1),
            rng.uniform(0.03, 0.15, 2),
            0.03,
        )
        d = float(capsule_box_2d(a, b, r, c, th, h))
        L = np.linalg.norm(b - a)
        z = np.r_[(b - a) / L, 0.0]
        R = np.column_stack([[0, 0, 1.0], np.cross(z, [0, 0, 1.0]), z])
        ref = query(capsule(r, L), np.r_[(a + b) / 2, 0.1], R,
                    box([2 * h[0], 2 * h[1], 0.6]), np.r_[c, 0.1], rot_z(th))  # fmt: skip
        assert d == pytest.approx(ref.distance, abs=1e-8)
        n_pen += d < 0
    assert n_pen > 30  # penetrating cases were exercised


def test_planner_link_lengths_masses_and_capsules_equal_mujocos(setup):
    m, model = setup.mj_model, setup.robot.model
    d = mujoco.MjData(m)
    for q in np.random.default_rng(1).uniform(setup.q_lo, setup.q_hi, (5, 3)):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        for name in reach.LINKS:  # link frames (hence lengths) as MuJoCo places its bodies
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            np.testing.assert_allclose(setup.robot.frame_position(name, q), d.xpos[b], atol=1e-12)
        ee = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, reach.EE)
        np.testing.assert_allclose(setup.robot.frame_position(reach.EE, q), d.site_xpos[ee],
                                   atol=1e-12)  # fmt: skip
    for i, name in enumerate(reach.LINKS):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        jid = model.getJointId(f"j{i + 1}")
        assert model.inertias[jid].mass == pytest.approx(m.body_mass[b], rel=1e-12)
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        lk = setup.links[i]
        assert lk.radius == m.geom_size[g, 0] and lk.length == pytest.approx(2 * m.geom_size[g, 1])
        coal_shape = setup.bodies[i].shape  # from Pinocchio's collision model
        assert coal_shape.radius == pytest.approx(lk.radius)
        assert 2 * coal_shape.halfLength == pytest.approx(lk.length)
    np.testing.assert_allclose(setup.tau_max, np.abs(m.actuator_ctrlrange).max(1))
    assert [o.name for o in setup.obstacles] == [b.name for b in setup.scenario.obstacles]


def test_planner_distances_equal_mujoco_geom_distances_on_random_configurations(setup):
    m = setup.mj_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    ft = np.zeros(6)
    checked = 0
    for _ in range(20):
        q = rng.uniform(setup.q_lo, setup.q_hi)
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mine = setup.clearances(q).reshape(len(reach.LINKS), -1)
        for i, lk in enumerate(setup.links):
            for j, ob in enumerate(setup.obstacles):
                g1 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, lk.name)
                g2 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, ob.name)
                dm = mujoco.mj_geomDistance(m, d, g1, g2, 10.0, ft)
                if dm > 0:  # MuJoCo's depth in penetration comes from its collider, skip it
                    assert mine[i, j] == pytest.approx(dm, abs=1e-6)
                    checked += 1
    assert checked > 80


def _check_plan(setup, plan):
    assert plan.success, plan.summary()
    assert plan.stats["max_dynamics_defect"] <= 1e-6
    ee = setup.robot.frame_position(reach.EE, plan.x("q")[-1])[:2]
    np.testing.assert_allclose(ee, setup.scenario.goal, atol=1e-6)
    assert np.abs(plan.u("tau")).max() <= setup.tau_max.max() + 1e-6
    clear = np.array([setup.clearances(q) for q in plan.x("q")[1:]])
    assert clear.min() >= setup.scenario.margin - 1e-6
    # both obstacles shape the motion: each has an active link at the margin
    per_obstacle = clear.reshape(len(clear), len(reach.LINKS), -1).min(axis=(0, 1))
    np.testing.assert_allclose(per_obstacle, setup.scenario.margin, atol=1e-5)
    audit = audit_plan(plan, setup.bodies, setup.obstacles, factor=10)
    assert audit.ok and audit.min_distance >= 0.0
    assert len(audit.pairs) == len(reach.LINKS) * len(setup.obstacles)
    ro, sim = reach.replay(setup, plan)
    assert sim["final_position_error_m"] <= FINAL_TOL
    assert sim["max_penetration_m"] == 0.0 and sim["contact_steps"] == 0
    assert ro.min_distance > 0.0
    # the planned torques do the work; the PD only corrects the discretisation error
    assert sim["max_feedback_torque_nm"] < 0.2 * setup.tau_max.max()
    return sim


def test_signed_distance_reach_solves_clears_both_boxes_and_replays_in_mujoco(setup, sd_plan):
    assert sd_plan.stats["homotopy_steps"] == 0
    _check_plan(setup, sd_plan)


def test_polytope_reach_solves_with_complementarity_and_replays_in_mujoco(setup, poly_plan):
    assert poly_plan.stats["max_complementarity_residual"] <= 1e-6
    assert poly_plan.stats["n_pairs"] == 6 * len(setup.pairs()) * setup.scenario.N
    _check_plan(setup, poly_plan)


def test_open_loop_torques_alone_drift_so_the_pd_term_is_needed(setup, sd_plan):
    _, sim = reach.replay(setup, sd_plan, kp=0.0, kd=0.0)
    assert sim["final_position_error_m"] > 5 * FINAL_TOL


def test_unknown_formulation_and_scenario_raise_errors_that_name_them(setup):
    with pytest.raises(ProblemError, match="sdf"):
        reach.problem(setup, "sdf")
    with pytest.raises(ProblemError, match="nowhere"):
        reach.build("nowhere")


def test_plan_reach_script_writes_report_plan_html_and_plots(tmp_path):
    sys.path.insert(0, str(ROOT / "scripts"))
    import plan_reach

    assert plan_reach.main(["--out", str(tmp_path)]) == 0
    r = json.loads((tmp_path / "report.json").read_text())
    keys = ("task", "scenario", "status", "solve_time_s", "iterations", "homotopy_steps",
            "max_dynamics_defect", "max_complementarity_residual", "min_clearance_m")  # fmt: skip
    assert all(k in r for k in keys)
    assert r["status"] == "solved" and r["min_clearance_m"] >= 0
    for key in ("final_position_error_m", "rms_position_error_m", "max_penetration_m"):
        assert key in r["sim"]
    for f in ("plan.npz", "playback.html", "plots.png"):
        assert (tmp_path / f).stat().st_size > 1000
    paths = {c.get("path", "") for c in read_html_commands(tmp_path / "playback.html")}
    for name in ("obstacle_1", "obstacle_2", "link3", "ghosts/plan"):
        assert any(name in p for p in paths), name
