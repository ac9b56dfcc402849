"""The arm-pushing world: a Franka Panda with the pusher tool, in the slider's scene.

Two Pandas: example-robot-data's URDF (the default) or the MuJoCo Menagerie's MJCF
(``models/menagerie/panda.xml``, ``robot="menagerie"``), both with the fingers locked.
"""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import coal
import mujoco
import numpy as np

from tasks.models import path as model_path
from tasks.pushing import (
    PUSHER_BODY,
    PUSHER_GEOM,
    PUSHER_PAIR,
    SLIDER_GEOM,
    TABLE_GEOM,
    SliderParams,
    read_slider_params,
)
from toolkit.errors import ModelError
from toolkit.geometry.shapes import CollisionBody, Obstacle, bodies_from_robot, box
from toolkit.robot.model import Robot
from toolkit.robot.urdf_scene import name_geoms, urdf_to_mujoco
from toolkit.sim.scene import add_box, compile_spec, geom_id, load_spec

if TYPE_CHECKING:
    from tasks.arm_pushing.scenarios import Scenario

ROBOTS = ("example-robot-data", "menagerie")
"""The Pandas the task can run on (``load_model(scenario, robot=...)``)."""
MENAGERIE_PANDA = model_path("menagerie", "panda.xml")
"""The Menagerie's Panda (kinematics, inertials, armature and damping as the Menagerie ships)."""
TOOL = model_path("arm_pushing", "tool.xml")
"""The pusher tool (rod, tip sphere, tip site) fixed to the hand."""
WORLD = model_path("pusher_slider")
"""The slider's world (table, slider support and friction, pusher contact pair): reused."""
HAND = "panda_hand"
TIP_SITE = "tool_tip"
TOOL_GEOMS = ("tool_rod", PUSHER_GEOM)
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
OBSTACLE_PREFIX = "obstacle_"
PAIR_FIELDS = ("condim", "friction", "solref", "solreffriction", "solimp", "margin", "gap")
TABLE_THICKNESS = 0.1
"""Thickness [m] of the Coal box standing for the table plane (its top at z = 0)."""


def panda_urdf() -> tuple[Path, Path]:
    """example-robot-data's panda URDF and the share directory of its package:// paths.

    Raises:
        ModelError: if example-robot-data is not installed.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelError("the arm-pushing task needs example-robot-data (pip install it)") from exc
    share = Path(dist.locate_file("cmeel.prefix/share"))
    urdf = share / "example-robot-data" / "robots" / "panda_description" / "urdf" / "panda.urdf"
    if not urdf.is_file():
        raise ModelError(f"example-robot-data has no panda URDF at {urdf}")
    return urdf, share


def _velocity_limits(urdf: Path, joints: list[str]) -> np.ndarray:
    """Joint speed limits [rad/s] of the URDF's <limit velocity=...> (MuJoCo has none)."""
    lim = {j.get("name"): j.find("limit") for j in ET.parse(urdf).getroot().findall("joint")}
    out = []
    for n in joints:
        e = lim.get(n)
        v = float(e.get("velocity", "inf")) if e is not None else np.inf
        out.append(v if v > 0 else np.inf)
    return np.array(out)


def _arm_spec(base: tuple[float, float, float]):
    """The panda (fingers locked) with the tool on its hand and every geom named."""
    urdf, share = panda_urdf()
    scene = urdf_to_mujoco(urdf, [share], lock_joints=FINGERS, base_pos=base, contype=1,
                           conaffinity=2)  # fmt: skip
    spec = scene.spec
    name_geoms(spec)
    tool = load_spec(TOOL)
    with _quiet():
        spec.body(HAND).add_frame().attach_body(tool.body("pusher_tool"), "", "")
    return scene, _velocity_limits(urdf, scene.joints)


def _menagerie_arm_spec(base: tuple[float, float, float]):
    """The Menagerie Panda with the task's names, fingers locked, torque motors and the tool.

    Bodies and arm joints get the URDF's ``panda_`` names (``link0`` -> ``panda_link0``,
    ``hand`` -> ``panda_hand``, ``joint1`` -> ``panda_joint1``); the finger joints, their tendon,
    equality and actuator go (the fingers stay closed, as the URDF's locked ones); the arm's
    position servos stay, named ``<joint>_motor`` as the URDF arm's torque motors: the task's
    computed-torque execution drives them through their own gain and bias (a servo's ctrl is
    the position whose force is the wanted torque), within their forcerange (87 / 12 N m).
    Collision geoms get the task's contact bits (contype 1, conaffinity 2: no self-collision).
    """
    spec = load_spec(MENAGERIE_PANDA)
    spec.option.integrator = load_spec(WORLD).option.integrator  # the world's (no warning)
    fingers = [j for j in spec.joints if j.name.startswith("finger_joint")]
    for act in list(spec.actuators):
        if act.trntype == mujoco.mjtTrn.mjTRN_JOINT:  # the arm's position servos stay
            act.name, act.target = f"panda_{act.target}_motor", f"panda_{act.target}"
        else:
            spec.delete(act)
    for el in [*spec.tendons, *spec.equalities, *spec.keys, *fingers]:
        spec.delete(el)
    for b in spec.bodies:
        b.name = f"panda_{b.name}"
    for j in spec.joints:
        j.name = f"panda_{j.name}"
    joints = [j.name for j in spec.joints]
    for g in spec.geoms:
        if g.contype or g.conaffinity:
            g.contype, g.conaffinity = 1, 2
    spec.body("panda_link0").pos = list(base)
    name_geoms(spec)
    with _quiet():
        spec.body(HAND).add_frame().attach_body(load_spec(TOOL).body("pusher_tool"), "", "")
    urdf, _ = panda_urdf()  # the same Franka joint speed limits (the MJCF has none)
    return _MenagerieScene(spec, joints), _velocity_limits(urdf, joints)


@dataclass
class _MenagerieScene:
    spec: mujoco.MjSpec
    joints: list[str]


def standing_box(name: str, x: float, y: float, half: float, height: float) -> Obstacle:
    """A square box of half side ``half`` [m] standing on the table, ``height`` [m] tall."""
    return Obstacle(name, box([2 * half, 2 * half, height]), np.array([x, y, height / 2]))


@dataclass
class ArmPushingModel:
    """Everything planner, audit and simulator share, read from the compiled scene.

    Attributes:
        model: MuJoCo model of the world (arm, tool, table, slider, obstacles).
        robot: the arm alone as a toolkit Robot (q = the 7 joint angles [rad]).
        params: slider numbers as the point pusher reads them (tip radius = the tool's).
        joints: arm joint names in q order.
        q_lo: lower joint limits [rad].
        q_hi: upper joint limits [rad].
        v_max: joint speed limits [rad/s] (from the URDF).
        effort: joint torque limits [N m] (the motors' ctrlrange).
        tip_height: height of the tool tip when pushing: the slider box's mid-height [m].
        obstacles: Coal obstacles (standing boxes) in the order of the scenario.
        table: Coal box whose top face is the table plane.
        bodies: Coal collision bodies of the arm and tool (poses casadi in q).
        slider_z: height of the slider box's centre [m].
    """

    model: mujoco.MjModel
    robot: Robot
    params: SliderParams
    joints: list[str]
    q_lo: np.ndarray
    q_hi: np.ndarray
    v_max: np.ndarray
    effort: np.ndarray
    tip_height: float
    obstacles: tuple[Obstacle, ...]
    table: Obstacle
    bodies: list[CollisionBody] = field(repr=False)
    slider_z: float = 0.0

    def slider_shape(self) -> coal.Box:
        """Coal box of the slider (full sizes) [m]."""
        p = self.params
        return box([2 * p.half_x, 2 * p.half_y, 2 * p.half_z])

    def geom_ids(self, names) -> list[int]:
        """MuJoCo geom ids of named geoms."""
        return [geom_id(self.model, n) for n in names]

    def arm_geoms(self) -> list[str]:
        """Names of the moving arm and tool geoms (the base link's excluded)."""
        return [b.name for b in self.bodies]

    def obstacle_names(self) -> list[str]:
        """MuJoCo geom names of the obstacles, in order."""
        return [f"{OBSTACLE_PREFIX}{i}" for i in range(len(self.obstacles))]


def build_model(
    obstacles: tuple[Obstacle, ...] = (), base=(0.0, 0.0, 0.0), robot: str = ROBOTS[0]
) -> ArmPushingModel:
    """Compile the world: the slider's scene, its free pusher replaced by the panda and tool.

    Args:
        obstacles: standing box obstacles (:func:`standing_box`), added as static geoms of the
            point pusher's ``obstacle`` class, each with a contact pair to the tool tip.
        base: position of the arm's base in the table frame [m].
        robot: which Panda (:data:`ROBOTS`): example-robot-data's URDF or the Menagerie's MJCF.

    Raises:
        ModelError: if a part is missing, the robot is unknown or MuJoCo refuses the result.
    """
    if robot not in ROBOTS:
        raise ModelError(f"unknown robot {robot!r}; choose from {', '.join(ROBOTS)}")
    make = _arm_spec if robot == ROBOTS[0] else _menagerie_arm_spec
    scene, v_max = make(tuple(base))
    robot = Robot.from_mjcf(scene.spec)
    world = load_spec(WORLD)
    pair = world.pair(PUSHER_PAIR)
    if pair is None or world.body(PUSHER_BODY) is None:
        raise ModelError(f"{WORLD} lacks the pusher body or the pair {PUSHER_PAIR!r}")
    keep = {k: getattr(pair, k) for k in PAIR_FIELDS}
    world.delete(world.body(PUSHER_BODY))  # takes the pair along: put it back on the tool tip
    if world.pair(PUSHER_PAIR) is not None:
        world.delete(world.pair(PUSHER_PAIR))
    world.add_pair(name=PUSHER_PAIR, geomname1=PUSHER_GEOM, geomname2=SLIDER_GEOM, **keep)
    for act in list(world.actuators):
        world.delete(act)
    with _quiet():
        world.worldbody.add_frame().attach_body(scene.spec.body("panda_link0"), "", "")
    for i, ob in enumerate(obstacles):
        half = np.asarray(ob.shape.halfSide, dtype=float)
        name = f"{OBSTACLE_PREFIX}{i}"
        add_box(world, name, half, ob.position, 0.0, default="obstacle")
        world.add_pair(name=f"tip_{name}", geomname1=PUSHER_GEOM, geomname2=name, condim=3)
    with _quiet():
        model = compile_spec(world, "arm-pushing scene")
    params = read_slider_params(model)
    box_id = geom_id(model, SLIDER_GEOM)
    slider_z = float(model.geom_pos[box_id, 2])
    jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in scene.joints]
    aid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{n}_motor")
           for n in scene.joints]  # fmt: skip
    if min(jid + aid) < 0:
        raise ModelError("arm-pushing scene lacks an arm joint or its motor")
    table = Obstacle(TABLE_GEOM, box([4.0, 4.0, TABLE_THICKNESS]),
                     np.array([0.0, 0.0, -TABLE_THICKNESS / 2]))  # fmt: skip
    moving = [n for n in _geom_names(robot) if not n.startswith("panda_link0")]
    return ArmPushingModel(
        model=model,
        robot=robot,
        params=params,
        joints=list(scene.joints),
        q_lo=model.jnt_range[jid, 0].copy(),
        q_hi=model.jnt_range[jid, 1].copy(),
        v_max=v_max,
        effort=np.where(
            model.actuator_forcelimited[aid],
            model.actuator_forcerange[aid, 1],
            model.actuator_ctrlrange[aid, 1],
        ),
        tip_height=slider_z,
        obstacles=tuple(obstacles),
        table=table,
        bodies=bodies_from_robot(robot, moving),
        slider_z=slider_z,
    )


def _geom_names(robot: Robot) -> list[str]:
    return [o.name for o in robot.collision_model.geometryObjects]


class _quiet:
    """Silence MuJoCo's warning about attaching with an empty prefix (names are kept)."""

    def __enter__(self):
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", UserWarning)

    def __exit__(self, *exc):
        self._w.__exit__(*exc)


def load_model(scenario: Scenario, *, robot: str = ROBOTS[0]) -> ArmPushingModel:
    """The task contract's model: the world of a scenario (its obstacles added).

    Args:
        scenario: the scenario.
        robot: which Panda (:data:`ROBOTS`, default example-robot-data's URDF).
    """
    rows = scenario.absolute_obstacles()
    return build_model(tuple(standing_box(f"{OBSTACLE_PREFIX}{i}", x, y, h, z)
                             for i, (x, y, h, z) in enumerate(rows)), robot=robot)  # fmt: skip
