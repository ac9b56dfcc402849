"""Springs, fixed tendons, actuators and equalities of MJCF robots against MuJoCo's own numbers."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import mujoco
import numpy as np
import pytest

from toolkit.errors import ModelError
from toolkit.robot.model import Robot
from toolkit.robot.mujoco_elements import element_errors, mujoco_quantities

COUPLINGS = Path(__file__).resolve().parent / "data" / "models" / "good" / "couplings.xml"
TOL = 1e-10


@pytest.fixture(scope="module")
def couplings() -> Robot:
    return Robot.from_mjcf(COUPLINGS)


def random_states(robot: Robot, n: int, seed: int, spread: float = 0.4):
    m, rng = robot.mj_model, np.random.default_rng(seed)
    for _ in range(n):
        qpos = m.qpos0 + spread * rng.normal(size=m.nq)
        qpos_d = mujoco.MjData(m)
        qpos_d.qpos[:] = qpos
        mujoco.mj_normalizeQuat(m, qpos_d.qpos)
        yield qpos_d.qpos.copy(), rng.uniform(-2, 2, m.nv), rng.uniform(-3, 3, m.nu)


def test_the_combined_model_reads_every_element_kind_by_name(couplings):
    r = couplings
    assert [t.name for t in r.tendons] == ["split", "differential", "rail_pole"]
    assert [e.kind for e in r.equalities] == [
        "joint", "joint", "tendon", "joint", "connect", "weld", "connect", "weld"
    ]  # fmt: skip
    assert [e.active for e in r.equalities].count(False) == 1
    kinds = {a.name: a.kind for a in r.actuators}
    assert kinds == {
        "torque": "motor", "servo": "position", "drive": "velocity", "grip": "position",
        "affine": "general", "limited": "motor",
    }  # fmt: skip
    assert r.frictionloss.tolist() == [0.2, 0.0, 0.5, 0.0, 0.0, 0.0]
    assert r.tendons[1].frictionloss == 0.1 and r.ignored == []


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_passive_forces_accelerations_tendons_actuators_and_equalities_match_mujoco(
    couplings, seed
):
    for qpos, qvel, ctrl in random_states(couplings, 3, seed):
        errors = element_errors(couplings, qpos, qvel, ctrl)
        assert max(errors.values()) < TOL, errors
        ref = mujoco_quantities(couplings, qpos, qvel, ctrl)
        assert np.abs(ref["passive_force"]).max() > 0.1  # the springs are doing something
        assert ref["equality_residual"].size == 21  # 1 + 1 + 1 + 3 + 6 + 3 + 6, one inactive


def test_joint_springs_are_minus_stiffness_times_the_distance_to_springref(couplings):
    q = np.array([0.9, 0.3, 0.01, 0.02, -0.4, 0.3])
    f = couplings.passive_force(q, np.zeros(6))
    assert f[0] == pytest.approx(-3 * (0.9 - 0.4)) and f[1] == pytest.approx(-1.5 * 0.5)
    split = couplings.tendons[0]  # length 0.015 inside the dead band 0.01..0.03: no tendon force
    assert split.length(q) == pytest.approx(0.015)
    assert f[2] == pytest.approx(-20 * 0.01) and f[3] == pytest.approx(0.0)


def test_rnea_inverts_forward_dynamics_with_springs_and_tendon_dampers(couplings):
    for qpos, qvel, _ in random_states(couplings, 2, 5):
        tau = np.random.default_rng(0).uniform(-1, 1, 6)
        a = couplings.forward_dynamics(qpos, qvel, tau)
        assert np.abs(couplings.rnea(qpos, qvel, a) - tau).max() < 1e-9
        M = couplings.mass_matrix(qpos)
        b = couplings.rnea(qpos, qvel, np.zeros(6))
        assert np.abs(M @ a + b - tau).max() < 1e-9


def test_the_element_functions_trace_through_casadi_symbols(couplings):
    q, v, u = ca.SX.sym("q", 6), ca.SX.sym("v", 6), ca.SX.sym("u", 6)
    f = ca.Function(
        "all", [q, v, u],
        [couplings.passive_force(q, v), couplings.actuator_force(q, v, u),
         couplings.equality_residual(q), couplings.equality_jacobian(q),
         couplings.tendon_lengths(q)],
    )  # fmt: skip
    for qpos, qvel, ctrl in random_states(couplings, 2, 7):
        ref = mujoco_quantities(couplings, qpos, qvel, ctrl)
        P, A, c, J, L = (np.array(x) for x in f(qpos, qvel, ctrl))
        assert np.abs(P.ravel() - ref["passive_force"]).max() < TOL
        assert np.abs(A.ravel() - ref["actuator_force"]).max() < TOL
        assert np.abs(c.ravel()[:6] - ref["equality_residual"][:6]).max() < TOL
        assert np.abs(J[:6] - ref["equality_jacobian"][:6]).max() < TOL
        assert np.abs(L.ravel() - ref["tendon_lengths"]).max() < TOL


def test_the_equality_jacobian_is_the_derivative_of_the_residual(couplings):
    q = ca.SX.sym("q", 6)  # hinge and slide only: dq/dt = v
    dres = ca.Function("d", [q], [ca.jacobian(couplings.equality_residual(q), q)])
    for qpos, _, _ in random_states(couplings, 3, 11):
        assert np.abs(np.array(dres(qpos)) - couplings.equality_jacobian(qpos)).max() < 1e-12


def test_actuator_clamps_ctrlrange_forcerange_and_the_joint_actuatorfrcrange(couplings):
    r, q, v = couplings, np.zeros(6), np.zeros(6)
    tau = r.actuator_force(q, v, [5.0, 10.0, 0.0, 0.0, 0.0, 10.0])
    assert tau[0] == pytest.approx(2.0)  # ctrl clamped to 1, gear 2
    assert tau[1] == pytest.approx(5.0)  # 30 * 10 clamped to forcerange 5
    assert tau[3] == pytest.approx(0.3)  # gear 0.5 * 10 clamped by actuatorfrcrange 0.3
    servo = r.actuators[1]
    assert (servo.kp, servo.kv, servo.forcerange) == (30.0, 2.0, (-5.0, 5.0))
    assert r.actuator_moments().shape == (6, 6)
    assert r.actuator_moments()[2:4, 3].tolist() == [0.5, 0.5]  # the grip drives the tendon
    limits = r.actuator_force_limits()
    assert limits[0].tolist() == [-1.0, 1.0]  # actuator force: ctrl x gain, before the gear
    assert limits[3].tolist() == [-20.0, 20.0]


def test_actuators_on_tendons_and_joints_drive_mujoco_to_the_same_accelerations(couplings):
    m, d = couplings.mj_model, mujoco.MjData(couplings.mj_model)
    for qpos, qvel, ctrl in random_states(couplings, 2, 3):
        d.qpos[:], d.qvel[:], d.ctrl[:] = qpos, qvel, ctrl
        mujoco.mj_forward(m, d)
        tau = couplings.actuator_force(qpos, qvel, ctrl)
        a = couplings.forward_dynamics(qpos, qvel, tau)
        assert np.abs(a - d.qacc_smooth).max() < TOL * max(1, np.abs(d.qacc_smooth).max())


def test_inactive_equalities_are_read_but_left_out_of_the_residual(couplings):
    held = [e for e in couplings.equalities if e.name == "held"][0]
    assert not held.active and held.objects == ("rail",)
    assert couplings.equality_residual(couplings.neutral()).shape == (21,)


def test_actuators_with_activation_dynamics_are_read_and_refuse_a_ctrl_to_force_map():
    xml = """<mujoco><worldbody><body><joint name="j"/><geom size="0.1" mass="1"/></body>
      </worldbody><actuator><general name="filtered" joint="j" dyntype="filter"
      dynprm="0.1"/></actuator></mujoco>"""
    robot = Robot.from_mjcf(xml)
    assert robot.actuators[0].dynamics == "filter"
    with pytest.raises(ModelError, match=r"\['filtered'\] have activation dynamics"):
        robot.actuator_force([0.0], [0.0], [1.0])


def test_a_urdf_robot_has_no_elements_and_its_passive_force_is_its_damping():
    robot = Robot.from_mjcf(COUPLINGS)
    bare = Robot(robot.model)
    assert bare.tendons == [] and bare.actuators == [] and bare.nu == 0
    v = np.ones(6)
    assert np.allclose(bare.passive_force(bare.neutral(), v), -robot.model.damping * v)
    assert bare.equality_residual(bare.neutral()).shape == (0,)


def test_ignoring_frictionloss_zeroes_the_dry_friction_and_disabled_flags_are_followed():
    robot = Robot.from_mjcf(COUPLINGS, ignore=("frictionloss",), geometry=False)
    assert not robot.frictionloss.any() and robot.tendons[1].frictionloss == 0.0
    xml = COUPLINGS.read_text().replace(
        '<option gravity="0 0 -9.81"/>',
        '<option gravity="0 0 -9.81"><flag spring="disable" frictionloss="disable"/></option>',
    )
    off = Robot.from_mjcf(xml, geometry=False)
    q = np.array([0.9, 0.3, 0.03, 0.03, -0.4, 0.3])
    f = off.passive_force(q, np.zeros(6))
    assert not f.any() and not off.frictionloss.any()
    assert element_errors(off, q, np.ones(6), np.zeros(6))["passive_force"] < TOL


def test_repr_counts_the_elements_and_tendon_limits_are_read(couplings):
    text = repr(couplings)
    assert "4 springs, 2 dry-friction dofs, 3 tendons, 8 equalities, 6 actuators" in text
    limits = couplings.tendon_limits()
    assert limits[0].tolist() == [0.0, 0.08] and np.isinf(limits[1:]).all()
