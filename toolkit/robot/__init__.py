"""Robots from MJCF (through MuJoCo's compiler) or URDF: casadi dynamics, MuJoCo scenes, checks."""

from toolkit.robot.actuators import Actuator
from toolkit.robot.equality import Equality
from toolkit.robot.model import Robot
from toolkit.robot.mujoco_check import compare_with_mujoco
from toolkit.robot.mujoco_elements import element_errors
from toolkit.robot.tendons import FixedTendon
from toolkit.robot.urdf_scene import UrdfScene, urdf_to_mujoco

__all__ = [
    "Actuator", "Equality", "FixedTendon", "Robot", "UrdfScene", "compare_with_mujoco",
    "element_errors", "urdf_to_mujoco",
]  # fmt: skip
