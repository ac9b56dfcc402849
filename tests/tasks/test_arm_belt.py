"""The arm-belt task: scene, kinematics against MuJoCo, grasp equalities, reach refusals."""

import mujoco
import numpy as np
import pytest

import tasks.arm_belt as arm_belt
from tasks.arm_belt.ik import GraspIK
from tasks.arm_belt.scene import GRASP_SITE
from toolkit.errors import InfeasibleError, ProblemError
from toolkit.task import check_task


@pytest.fixture(scope="module")
def model():
    return arm_belt.load_model(arm_belt.SCENARIOS["nominal"])


def _set_arm(mj, d, arm, q):
    for n, qi in zip(arm.joints, q, strict=True):
        d.qpos[mj.jnt_qposadr[mj.joint(f"{arm.name}_{n}").id]] = qi


def test_the_package_follows_the_task_contract():
    check_task(arm_belt)


def test_both_arms_casadi_grasp_points_match_mujoco_sites_at_random_configurations(model):
    mj = model.compile((6, 74))
    d = mujoco.MjData(mj)
    rng = np.random.default_rng(0)
    for _ in range(5):
        qs = [rng.uniform(a.q_lo, a.q_hi) for a in model.arms]
        for arm, q in zip(model.arms, qs, strict=True):
            _set_arm(mj, d, arm, q)
        mujoco.mj_forward(mj, d)
        for arm, q in zip(model.arms, qs, strict=True):
            p, axis = arm.grasp(q)
            sid = mj.site(f"{arm.name}_{GRASP_SITE}").id
            assert np.linalg.norm(np.ravel(p) - d.site_xpos[sid]) < 1e-9
            assert np.linalg.norm(np.ravel(axis) - d.site_xmat[sid].reshape(3, 3)[:, 2]) < 1e-9


def _hold(mj, d, model, qs, steps):
    """Hold both arms at qs with a stiff PD on top of MuJoCo's bias forces."""
    for _ in range(steps):
        mujoco.mj_forward(mj, d)
        for arm, q in zip(model.arms, qs, strict=True):
            jid = [mj.joint(f"{arm.name}_{n}").id for n in arm.joints]
            dof, adr = mj.jnt_dofadr[jid], mj.jnt_qposadr[jid]
            tau = d.qfrc_bias[dof] + 400.0 * (q - d.qpos[adr]) - 40.0 * d.qvel[dof]
            d.ctrl[[mj.actuator(f"{arm.name}_{n}_motor").id for n in arm.joints]] = tau
        mujoco.mj_step(mj, d)


def test_the_grasp_equalities_hold_a_vertex_at_the_site_and_let_go_when_switched_off(model):
    gv = (6, 74)
    mj = model.compile(gv)
    d = mujoco.MjData(mj)
    mujoco.mj_forward(mj, d)
    rest = d.flexvert_xpos[list(gv)].copy()
    lift = np.array([0.0, 0.0, 0.03])
    qs = [GraspIK(arm, np.array([0.0, 1.0])).solve(rest[arm.hand] + lift) for arm in model.arms]
    for arm, q in zip(model.arms, qs, strict=True):
        _set_arm(mj, d, arm, q)
    eqs = [mj.eq(f"{arm.name}_grasp").id for arm in model.arms]
    d.eq_active[eqs] = 1
    _hold(mj, d, model, qs, 250)
    for arm in model.arms:
        site = d.site_xpos[mj.site(f"{arm.name}_{GRASP_SITE}").id]
        vertex = d.flexvert_xpos[gv[arm.hand]]
        assert np.linalg.norm(site - vertex) < 1e-3
        assert vertex[2] > rest[arm.hand, 2] + 0.025  # lifted with the site
    d.eq_active[eqs] = 0
    _hold(mj, d, model, qs, 250)
    for arm in model.arms:
        assert d.flexvert_xpos[gv[arm.hand], 2] < rest[arm.hand, 2] + 0.01  # dropped back


def test_a_layout_beyond_the_arms_reach_is_refused_naming_the_arm_and_the_distance():
    far = arm_belt.Scenario(name="far_bases", base_y=1.0)
    with pytest.raises(InfeasibleError, match=r"beyond the left arm's reach \(\d\.\d+ m"):
        arm_belt.check_reach(arm_belt.load_model(far))


def test_bad_cell_settings_and_foreign_models_are_refused_naming_the_setting(model):
    with pytest.raises(ProblemError, match="arm_margin"):
        arm_belt.Scenario(arm_margin=-0.01)
    with pytest.raises(ProblemError, match="belt_drive Scenario"):
        arm_belt.Scenario(belt="nominal")
    with pytest.raises(ProblemError, match="not loaded for this scenario"):
        arm_belt.plan(arm_belt.SCENARIOS["spread"], model)
