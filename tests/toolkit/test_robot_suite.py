"""The dm_control suite's MJCF (shipped by the dm-control wheel): loaded and checked like MuJoCo."""

from __future__ import annotations

import warnings
from pathlib import Path

import dm_control
import numpy as np
import pytest

from toolkit.errors import ModelError
from toolkit.robot.model import Robot
from toolkit.robot.mujoco_elements import element_errors

SUITE = Path(dm_control.__file__).resolve().parent / "suite"
TOL = 1e-10

#: Models without tendons (the 11 of the issue): all load; all but swimmer without ignore.
WITHOUT_TENDONS = [
    "acrobot", "cartpole", "cheetah", "finger", "hopper", "humanoid", "humanoid_CMU",
    "pendulum", "reacher", "walker",
]  # fmt: skip
#: Models with fixed tendons, tendon actuators and tendon equalities.
COUPLED = ["point_mass", "manipulator", "stacker"]
#: Refused by name, with the ignore key that loads them.
REFUSED = {
    "swimmer": ("fluid", r"fluid forces \(option\) \['density=3000.0'\]"),
    "fish": ("fluid", r"fluid forces"),
    "ball_in_cup": ("tendon", r"spatial tendons .*\['string'\]"),
    "quadruped": ("hfield", r"height-field or SDF geoms \['terrain'\]"),
}


def load(name: str, **kwargs) -> Robot:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*settotalmass.*")
        return Robot.from_mjcf(SUITE / f"{name}.xml", geometry=False, **kwargs)


def assert_matches_mujoco(robot: Robot, seed: int = 0, states: int = 3) -> dict[str, float]:
    m, rng = robot.mj_model, np.random.default_rng(seed)
    worst: dict[str, float] = {}
    for _ in range(states):
        qpos = m.qpos0 + 0.3 * rng.normal(size=m.nq)
        for j in range(m.njnt):  # unit quaternions for free and ball joints
            kind, a = int(m.jnt_type[j]), int(m.jnt_qposadr[j])
            if kind < 2:
                sl = slice(a + 3, a + 7) if kind == 0 else slice(a, a + 4)
                qpos[sl] /= np.linalg.norm(qpos[sl])
        qvel, ctrl = rng.uniform(-1, 1, m.nv), rng.uniform(-1, 1, m.nu)
        for key, err in element_errors(robot, qpos, qvel, ctrl).items():
            worst[key] = max(worst.get(key, 0.0), err)
    assert max(worst.values(), default=0.0) < TOL, worst
    return worst


def test_the_suite_lists_the_models_this_corpus_names():
    names = {p.stem for p in SUITE.glob("*.xml")}
    assert set(WITHOUT_TENDONS) | set(COUPLED) | set(REFUSED) <= names


@pytest.mark.parametrize("name", WITHOUT_TENDONS)
def test_suite_models_without_tendons_load_without_ignore_and_match_mujoco(name):
    robot = load(name)
    assert robot.ignored == [] and (robot.nq, robot.nv) == (robot.mj_model.nq, robot.mj_model.nv)
    assert_matches_mujoco(robot)


def test_springs_and_dry_friction_of_the_suite_are_read_not_refused():
    cheetah, finger = load("cheetah"), load("finger")
    assert len(cheetah.elements.springs) == 6
    assert finger.frictionloss.max() > 0
    q, v = cheetah.neutral(), np.zeros(cheetah.nv)
    assert np.abs(cheetah.passive_force(q + 0.2, v)).max() > 1.0


@pytest.mark.parametrize("name", COUPLED)
def test_suite_models_with_fixed_tendons_and_equalities_load_with_their_couplings(name):
    robot = load(name)
    m = robot.mj_model
    assert robot.ignored == [] and len(robot.tendons) == m.ntendon > 0
    assert len(robot.equalities) == m.neq and len(robot.actuators) == m.nu
    assert any(a.transmission == "tendon" for a in robot.actuators)
    worst = assert_matches_mujoco(robot)
    assert {"tendon_lengths", "tendon_jacobian", "equality_jacobian"} <= set(worst)


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_suite_models_with_fluid_spatial_tendons_or_height_fields_are_refused_by_name(name):
    key, message = REFUSED[name]
    with pytest.raises(ModelError, match=rf"(?s){message}.*ignore=\('{key}',\)"):
        load(name)


def test_the_swimmer_loads_when_its_fluid_forces_are_ignored_and_matches_mujoco_without_them():
    with pytest.warns(UserWarning, match=r"ignores fluid forces"):
        robot = load("swimmer", ignore=("fluid",))
    assert "fluid" in robot.ignored[0]
    m = robot.mj_model
    m.opt.density = 0.0  # MuJoCo without the ignored part: the rest agrees
    m.opt.viscosity = 0.0
    assert_matches_mujoco(robot)


@pytest.mark.slow
def test_the_dog_with_85_dofs_tendon_actuators_and_springs_matches_mujoco():
    robot = load("dog")
    assert robot.nv == 85 and len(robot.tendons) > 0
    assert_matches_mujoco(robot, states=2)
