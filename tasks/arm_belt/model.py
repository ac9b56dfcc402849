"""The arm-belt model: the belt's numbers, both arms' casadi kinematics and Coal geometry."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from tasks.arm_belt.scenarios import Scenario
from tasks.arm_belt.scene import (
    ARMS,
    GRASP_SITE,
    HAND_OF,
    PANDA,
    arm_scene,
    compile_world,
)
from tasks.belt_drive import BeltModel
from tasks.belt_drive import load_model as load_belt_model
from toolkit.errors import ModelError, ProblemError
from toolkit.geometry.shapes import CollisionBody, Obstacle, bodies_from_robot, box, cylinder
from toolkit.robot.model import Robot
from toolkit.robot.urdf_scene import example_robot_urdf

#: Half width [m] of the closed finger pads across the gripper's closing direction (the belt
#: planner's hands are spheres of this radius by default, its hand margin keeping them clear).
FINGER_HALF_WIDTH = 0.00875
#: Thickness [m] of the Coal box standing for the table (its top at the table plane).
TABLE_THICKNESS = 0.1


@dataclass(frozen=True, eq=False)
class Arm:
    """One Panda of the cell.

    Attributes:
        name: "left" or "right" (its prefix in the scene is ``<name>_``).
        hand: The belt hand it holds (0: hand a, 1: hand b).
        robot: The arm alone as a toolkit Robot in world coordinates (q = its 7 joints [rad]).
        joints: Joint names (without the prefix), in q order.
        q_lo: Lower joint limits [rad].
        q_hi: Upper joint limits [rad].
        v_max: Joint speed limits [rad/s] (the URDF's).
        effort: Joint torque limits [N m] (the URDF's, the motors' ctrlrange).
        base: World position of the base [m].
        bodies: Coal collision bodies of the moving links (names without the prefix).
    """

    name: str
    hand: int
    robot: Robot
    joints: list[str]
    q_lo: np.ndarray
    q_hi: np.ndarray
    v_max: np.ndarray
    effort: np.ndarray
    base: np.ndarray
    bodies: list[CollisionBody] = field(repr=False)

    def grasp(self, q):
        """World position (3,) [m] of the grasp site and the gripper axis (3,) at q."""
        p, R = self.robot.frame_pose(GRASP_SITE, q)
        return p, R[:, 2]


@dataclass(frozen=True, eq=False)
class ArmBeltModel:
    """Everything planner and simulator share.

    Attributes:
        scenario: The scenario.
        belt: The belt-drive model, its hand radius the fingertips' half width.
        arms: The left and the right arm.
        obstacles: Coal obstacles: the table, both pulleys' cores and flanges, the carriage.
    """

    scenario: Scenario
    belt: BeltModel
    arms: tuple[Arm, Arm]
    obstacles: tuple[Obstacle, ...]

    def compile(self, grasp_vertices: tuple[int, int]) -> mujoco.MjModel:
        """The MuJoCo scene with inactive grasp connects on the given vertices (a, b)."""
        return compile_world(self.scenario, tuple(grasp_vertices))


def _velocity_limits(joints: list[str]) -> np.ndarray:
    urdf, _ = example_robot_urdf(PANDA)
    lim = {j.get("name"): j.find("limit") for j in ET.parse(urdf).getroot().findall("joint")}
    return np.array([float(lim[n].get("velocity", "inf")) for n in joints])


def _arm(scenario: Scenario, name: str) -> Arm:
    scene = arm_scene(scenario, name)
    robot = Robot.from_mjcf(scene.spec)
    mj = robot.mj_model
    jid = [mj.joint(n).id for n in scene.joints]
    moving = [o.name for o in robot.collision_model.geometryObjects
              if not o.name.startswith("panda_link0")]  # fmt: skip
    return Arm(
        name=name,
        hand=HAND_OF[name],
        robot=robot,
        joints=list(scene.joints),
        q_lo=mj.jnt_range[jid, 0].copy(),
        q_hi=mj.jnt_range[jid, 1].copy(),
        v_max=_velocity_limits(scene.joints),
        effort=np.asarray(scene.effort, dtype=float),
        base=scenario.bases()[ARMS.index(name)],
        bodies=bodies_from_robot(robot, moving),
    )


def _obstacles(belt: BeltModel) -> tuple[Obstacle, ...]:
    """Table, pulley cores and flanges (pulley 2 at the retracted stop), the carriage."""
    z0 = belt.table_z
    out = [Obstacle("table", box([2.0, 2.0, TABLE_THICKNESS]),
                    np.array([0.0, 0.0, z0 - TABLE_THICKNESS / 2]))]  # fmt: skip
    for pul in belt.pulleys:
        c = pul.center
        out.append(Obstacle(f"{pul.name}_core", cylinder(pul.radius, pul.core_top),
                            np.array([c[0], c[1], z0 + pul.core_top / 2])))  # fmt: skip
        out.append(Obstacle(f"{pul.name}_flange", cylinder(pul.flange_radius, pul.flange_thickness),
                            np.array([c[0], c[1], z0 + pul.flange_mid])))  # fmt: skip
    c2 = belt.pulleys[1].center
    out.append(Obstacle("carriage", box([0.02, 0.02, 0.004]), np.array([c2[0], c2[1], -0.003])))
    return tuple(out)


def load_model(scenario: Scenario) -> ArmBeltModel:
    """The task contract's model: the belt's numbers and both arms, read from the scenes.

    Raises:
        ProblemError: Not an arm_belt Scenario, or a layout that makes no scene.
        ModelError: A scene lacks a part the task needs.
    """
    if not isinstance(scenario, Scenario):
        raise ProblemError(f"load_model needs an arm_belt Scenario, got {type(scenario)}")
    belt = load_belt_model(scenario.belt)
    belt = replace(belt, hand_radius=FINGER_HALF_WIDTH)
    arms = (_arm(scenario, "left"), _arm(scenario, "right"))
    for arm in arms:
        if arm.robot.nq != 7 or not np.all(np.isfinite(arm.effort)):
            raise ModelError(f"arm {arm.name}: expected 7 joints with effort limits")
    return ArmBeltModel(scenario, belt, arms, _obstacles(belt))
