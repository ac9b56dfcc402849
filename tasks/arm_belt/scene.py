"""The dual-arm belt scene: the belt drive's MJCF with two Pandas attached through MjSpec."""

from __future__ import annotations

import warnings

import mujoco
import numpy as np

from tasks.arm_belt.scenarios import Scenario
from tasks.belt_drive import scene_xml
from toolkit.robot.urdf_scene import UrdfScene, example_robot_urdf, name_geoms, urdf_to_mujoco
from toolkit.sim.scene import compile_spec

#: The Panda of example-robot-data (fingers locked closed, as in tasks/arm_pushing).
PANDA = "panda_description/urdf/panda.urdf"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
#: The body at the fingertips' centre (the URDF's TCP) and the grasp site on it.
TCP_BODY = "panda_hand_tcp"
GRASP_SITE = "grasp"
#: The grasp point lies this far beyond the TCP along the gripper axis [m]: the held vertex
#: sits between the fingertips' last 2.5 mm, so the fingertips stay 2.5 mm above the table
#: when the vertex lies on it (they reach 9.5 mm beyond the TCP).
GRASP_DEPTH = 0.007
#: Arm names, their prefixes in the scene and the belt hand each holds (0: hand a, 1: hand b).
ARMS = ("left", "right")
HAND_OF = {"left": 0, "right": 1}
#: Contact bits. Belt: 1|2 (its own), pulleys 1, table 2 (the belt scene's); added here: bit 8
#: on the pulleys, the tensioner and the table (what the hands touch), one bit per arm.
ENV_BIT = 8
ARM_BIT = {"left": 16, "right": 32}
#: Hand and finger geoms collide with the world's ENV_BIT and the other arm, never the belt
#: (finger contact with the belt is not modelled: the grasp is an equality).
GRIPPER_BODIES = ("panda_hand", "panda_leftfinger", "panda_rightfinger")
#: Half the table's size [m] in the arm scene (wide enough for the arm bases).
TABLE_HALF = (0.5, 0.8, 0.01)


def yaw_quat(yaw: float) -> list[float]:
    """Quaternion (w, x, y, z) of a rotation by ``yaw`` [rad] about z."""
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]


def arm_yaw(arm: str) -> float:
    """Base yaw [rad] of an arm: each faces the pulleys (left -90 deg, right +90 deg)."""
    return -np.pi / 2 if arm == "left" else np.pi / 2


def arm_scene(scenario: Scenario, arm: str) -> UrdfScene:
    """One Panda at its base (fingers locked, geoms named, the grasp site on the TCP body)."""
    urdf, share = example_robot_urdf(PANDA)
    base = scenario.bases()[ARMS.index(arm)]
    quat, dt = yaw_quat(arm_yaw(arm)), scenario.belt.timestep
    scene = urdf_to_mujoco(urdf, [share], lock_joints=FINGERS, base_pos=base, base_quat=quat,
                           timestep=dt)  # fmt: skip
    name_geoms(scene.spec)
    scene.spec.body(TCP_BODY).add_site(name=GRASP_SITE, pos=[0.0, 0.0, GRASP_DEPTH])
    return scene


def _contact_bits(scene: UrdfScene, arm: str) -> None:
    other = ARM_BIT["right" if arm == "left" else "left"]
    for g in scene.spec.geoms:
        body = g.parent.name
        g.contype = ARM_BIT[arm]
        if body == "panda_link0":  # the base stands on the table: never in contact
            g.contype = g.conaffinity = 0
        elif body in GRIPPER_BODIES:
            g.conaffinity = ENV_BIT | other
        else:  # links touch the belt too (reported), the pulleys, the table, the other arm
            g.conaffinity = 1 | 2 | ENV_BIT | other


def _world(scenario: Scenario) -> mujoco.MjSpec:
    """The belt scene without its mocap hands, the table widened, bit 8 on the fixed parts."""
    spec = mujoco.MjSpec.from_string(scene_xml(scenario.belt, ()))
    for hand in ("hand", "hand2"):
        spec.delete(spec.body(hand))
    for g in spec.geoms:
        if g.name == "table":
            g.size = list(TABLE_HALF)
            g.pos = [g.pos[0], 0.0, g.pos[2]]
        if g.name == "table" or g.name == "carriage" or g.name.startswith("pulley"):
            g.contype = g.contype | ENV_BIT
    return spec


def world_spec(scenario: Scenario, grasp_vertices: tuple[int, int]) -> mujoco.MjSpec:
    """The scene: belt drive, both arms (prefix ``<arm>_``), inactive grasp connects.

    Args:
        scenario: The scenario.
        grasp_vertices: Belt vertex of hand a (held by the left arm) and of hand b (right).

    Returns:
        The spec; connect ``<arm>_grasp`` ties belt vertex to the arm's TCP body (its anchor
        on the TCP body is set by :func:`compile_world`).
    """
    spec = _world(scenario)
    for arm in ARMS:
        scene = arm_scene(scenario, arm)
        _contact_bits(scene, arm)
        frame = spec.worldbody.add_frame()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            frame.attach_body(scene.spec.body("panda_link0"), f"{arm}_", "")
        vertex = grasp_vertices[HAND_OF[arm]]
        spec.add_equality(
            name=f"{arm}_grasp", type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=f"belt_{vertex}", name2=f"{arm}_{TCP_BODY}", active=False,
            solref=[0.004, 1.0],
        )  # fmt: skip
    return spec


def compile_world(scenario: Scenario, grasp_vertices: tuple[int, int]) -> mujoco.MjModel:
    """Compile :func:`world_spec`; each connect holds its vertex at the arm's grasp site."""
    model = compile_spec(world_spec(scenario, grasp_vertices), "arm-belt scene")
    for arm in ARMS:
        eq = model.eq(f"{arm}_grasp").id
        model.eq_data[eq, :3] = 0.0
        model.eq_data[eq, 3:6] = [0.0, 0.0, GRASP_DEPTH]
    return model
