"""Robots from MJCF (through MuJoCo's compiler) or URDF: casadi dynamics, MuJoCo scenes, checks."""

from toolkit.robot.model import Robot
from toolkit.robot.mujoco_check import compare_with_mujoco
from toolkit.robot.urdf_scene import UrdfScene, urdf_to_mujoco

__all__ = ["Robot", "UrdfScene", "compare_with_mujoco", "urdf_to_mujoco"]
