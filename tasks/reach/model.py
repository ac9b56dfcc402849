"""The reach model: models/arm3 with a scenario's boxes, read once for planner, audit and replay."""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import mujoco
import numpy as np

from tasks.models import path as model_path
from tasks.reach.scenarios import Scenario
from toolkit.errors import ProblemError
from toolkit.geometry.analytic import point_box_2d
from toolkit.geometry.capsule_box import capsule_box_2d
from toolkit.geometry.shapes import CollisionBody, Obstacle, bodies_from_robot, box
from toolkit.robot.model import Robot

MODEL = model_path("arm3")
LINKS = ("link1", "link2", "link3")
JOINTS = ("j1", "j2", "j3")
EE = "ee"
OBSTACLE_RGBA = (0.85, 0.35, 0.25, 1.0)


@dataclass
class LinkCapsule:
    """A link's capsule as MuJoCo compiled it: core end points in its body frame, radius.

    Attributes:
        name: geom (and body) name.
        p0: core start (3,) in the body frame [m].
        p1: core end (3,) in the body frame [m].
        radius: capsule radius [m].
    """

    name: str
    p0: np.ndarray
    p1: np.ndarray
    radius: float

    @property
    def length(self) -> float:
        """Core length [m]."""
        return float(np.linalg.norm(self.p1 - self.p0))


@dataclass
class ReachModel:
    """Everything the planner, the audit and the replay share, read from one MJCF text.

    Attributes:
        xml: MJCF text with the obstacles.
        robot: toolkit Robot (Pinocchio + casadi) of that text.
        mj_model: MuJoCo's compiled model of that text.
        links: link capsules (from MuJoCo's geoms).
        boxes: obstacle name -> (centre (2,) [m], yaw [rad], half extents (2,) [m]) from MuJoCo.
        obstacles: Coal obstacles for the audit (the same boxes, as MuJoCo compiled them).
        bodies: Coal collision bodies of the links (from Pinocchio's collision model).
        tau_max: torque bound per joint [N m] (the motors' ctrlrange times gear).
        q_lo: lower joint limits [rad].
        q_hi: upper joint limits [rad].
    """

    xml: str
    robot: Robot
    mj_model: mujoco.MjModel
    links: list[LinkCapsule]
    boxes: dict[str, tuple[np.ndarray, float, np.ndarray]]
    obstacles: list[Obstacle]
    bodies: list[CollisionBody] = field(default_factory=list)
    tau_max: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_lo: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_hi: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def ee_xy(self, q) -> np.ndarray:
        """End-effector position (x, y) [m] at a numeric q [rad] (planner kinematics)."""
        return np.asarray(self.robot.frame_position(EE, np.asarray(q, dtype=float)))[:2]

    def segments(self, q) -> list[tuple]:
        """World (x, y) end points of each link's capsule core at q (casadi or numpy)."""
        out = []
        for lk in self.links:
            p, R = self.robot.frame_position(lk.name, q), self.robot.frame_rotation(lk.name, q)
            a, b = p + R @ lk.p0, p + R @ lk.p1
            out.append((a[:2], b[:2]))
        return out

    def pairs(self, margin: float) -> list[tuple[int, str]]:
        """(link index, obstacle name) pairs that can come within ``margin`` [m] of each other.

        A link's capsule core stays within its reach (the chain lengths up to its far end) of
        the first joint's axis; a box farther from that axis than reach + radius + margin can
        never violate the constraint, so the pair is left out of the NLP (the clearance audit
        still checks every pair).
        """
        origin = np.asarray(self.robot.frame_position(LINKS[0], np.zeros(3)))[:2]
        out, reach = [], 0.0
        for i, lk in enumerate(self.links):
            reach_i = reach + max(np.linalg.norm(lk.p0), np.linalg.norm(lk.p1))
            if i + 1 < len(self.links):
                nxt = self.robot.model.jointPlacements[i + 2].translation
                reach += float(np.linalg.norm(nxt))
            for name, (c, th, h) in self.boxes.items():
                far = float(point_box_2d(origin, c, th, h)) - reach_i - lk.radius
                if far <= margin:
                    out.append((i, name))
        return out

    def clearances(self, q) -> np.ndarray:
        """Signed distances [m] (links x obstacles, flattened) at a numeric q [rad]."""
        return np.array(
            [
                float(capsule_box_2d(a, b, lk.radius, c, th, h))
                for lk, (a, b) in zip(self.links, self.segments(np.asarray(q, float)), strict=True)
                for (c, th, h) in self.boxes.values()
            ]
        )

    def check(self, scenario: Scenario) -> None:
        """Refuse a scenario whose obstacles are not the ones this model was loaded with.

        Raises:
            ProblemError: naming both obstacle lists.
        """
        names = [ob.name for ob in scenario.obstacles]
        if names != list(self.boxes):
            raise ProblemError(
                f"reach: the model has obstacles {list(self.boxes)}, the scenario {names}; "
                "load the model of this scenario (load_model(scenario))"
            )


def scene_xml(obstacles, model=MODEL) -> str:
    """The arm3 MJCF with box obstacles added as static world geoms (through MjSpec).

    Args:
        obstacles: Coal box obstacles (pose = the box centre, ``halfSide`` = MuJoCo's size).
        model: the MJCF file to start from.

    Raises:
        ProblemError: an obstacle that is not a box, or a name already in the model.
    """
    spec = mujoco.MjSpec.from_file(str(model))
    for ob in obstacles:
        if not isinstance(ob.shape, coal.Box):
            raise ProblemError(f"reach: obstacle {ob.name!r} must be a box (coal.Box)")
        if spec.geom(ob.name) is not None:
            raise ProblemError(f"reach: obstacle name {ob.name!r} is already a geom of the model")
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.asarray(ob.rotation, dtype=float).ravel())
        g = spec.worldbody.add_geom()
        g.name = ob.name
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = np.asarray(ob.shape.halfSide, dtype=float)
        g.pos = np.asarray(ob.position, dtype=float)
        g.quat = quat
        g.rgba = OBSTACLE_RGBA
    spec.compile()
    return spec.to_xml()


def _geom(m: mujoco.MjModel, name: str) -> int:
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
    if g < 0:
        raise ProblemError(f"reach: the model has no geom '{name}'")
    return g


def _geom_rotation(m: mujoco.MjModel, g: int) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.geom_quat[g])
    return R.reshape(3, 3)


def link_capsules(m: mujoco.MjModel) -> list[LinkCapsule]:
    """The links' capsules (core end points in the body frame, radius) as MuJoCo compiled them.

    Raises:
        ProblemError: a link geom missing or not a capsule.
    """
    links = []
    for name in LINKS:
        g = _geom(m, name)
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE:
            raise ProblemError(f"reach: the model needs a capsule geom '{name}'")
        axis = _geom_rotation(m, g)[:, 2] * m.geom_size[g, 1]
        pos = np.array(m.geom_pos[g])
        links.append(LinkCapsule(name, pos - axis, pos + axis, float(m.geom_size[g, 0])))
    return links


def compiled_boxes(m: mujoco.MjModel, names) -> tuple[dict, list[Obstacle]]:
    """Box geoms as MuJoCo compiled them: planar (centre, yaw, half extents) and Coal obstacles.

    Raises:
        ProblemError: a name that is not a box geom.
    """
    boxes, obstacles = {}, []
    for name in names:
        g = _geom(m, name)
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:
            raise ProblemError(f"reach: geom '{name}' is not a box")
        ob = Obstacle(name, box(2 * m.geom_size[g]), m.geom_pos[g], _geom_rotation(m, g))
        center, half, yaw = ob.planar_footprint()  # refuses a tilted box
        boxes[name] = (center, yaw, half)
        obstacles.append(ob)
    return boxes, obstacles


def torque_bounds(m: mujoco.MjModel, nv: int) -> np.ndarray:
    """Largest joint torque [N m] per dof: each motor's |ctrlrange| times its gear."""
    tau = np.zeros(nv)
    for a in range(m.nu):
        j = m.actuator_trnid[a, 0]
        tau[m.jnt_dofadr[j]] = float(
            np.max(np.abs(m.actuator_ctrlrange[a])) * m.actuator_gear[a, 0]
        )
    return tau


def load_model(scenario: Scenario) -> ReachModel:
    """Write the scenario's boxes into models/arm3 and load the planner's and MuJoCo's models.

    Args:
        scenario: the scenario (its obstacles go into the MJCF).

    Returns:
        The model; every number (link lengths, radii, masses, damping, armature, torque and
        joint limits, box poses and sizes) comes from MuJoCo's compiled model of one MJCF text.
    """
    xml = scene_xml(scenario.obstacles)
    robot = Robot.from_mjcf(xml, base_dir=MODEL.parent)
    m = robot.mj_model
    boxes, obstacles = compiled_boxes(m, [ob.name for ob in scenario.obstacles])
    jr = np.array([m.jnt_range[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]
                   for j in JOINTS])  # fmt: skip
    return ReachModel(
        xml, robot, m, link_capsules(m), boxes, obstacles,
        bodies_from_robot(robot, list(LINKS)), torque_bounds(m, robot.nv), jr[:, 0], jr[:, 1],
    )  # fmt: skip


def ee_positions(m: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """End-effector site positions (K, 3) [m] of MuJoCo's kinematics for (K, nq) joints."""
    d = mujoco.MjData(m)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, EE)
    out = np.empty((len(qpos), 3))
    for k, qk in enumerate(np.asarray(qpos, dtype=float)):
        d.qpos[:] = qk
        mujoco.mj_kinematics(m, d)
        out[k] = d.site_xpos[site]
    return out
