"""Robots from MJCF/URDF: Pinocchio model, casadi rigid-body functions, MuJoCo comparison."""

from toolkit.robot.model import Robot
from toolkit.robot.mujoco_check import compare_with_mujoco

__all__ = ["Robot", "compare_with_mujoco"]
