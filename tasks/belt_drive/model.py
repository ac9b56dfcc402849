"""The belt-drive model: the task's physical numbers read back from the compiled MuJoCo scene."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from tasks.belt_drive.identify import KeypointBeltParams, stretch_test
from tasks.belt_drive.scenarios import Scenario, open_belt_length
from tasks.belt_drive.scene import HANDS, compile_scene
from toolkit.errors import ModelError, ProblemError

#: Keypoints of the identified keypoint belt (if they divide the belt's vertex count, else 10).
N_KEYPOINTS = 8


@dataclass(frozen=True, eq=False)
class Pulley:
    """One pulley as the MJCF builds it: a cylinder core under a wider flange, on a hinge.

    Attributes:
        name: Body name in the scene.
        center: Axis position in the table plane [m] (pulley 2: at the retracted tensioner stop).
        radius: Core (pitch) radius [m].
        flange_radius: Flange radius [m].
        core_top: Height of the core's top above the table [m].
        flange_thickness: Thickness of the flange on top of the core [m].
        flange_top: Height of the flange's top above the table [m].
    """

    name: str
    center: np.ndarray
    radius: float
    flange_radius: float
    core_top: float
    flange_thickness: float
    flange_top: float

    @property
    def flange_mid(self) -> float:
        """Height of the flange's mid-plane above the table [m]."""
        return self.flange_top - 0.5 * self.flange_thickness


@dataclass(frozen=True, eq=False)
class BeltModel:
    """What the planner and the checks know of the scene, all read from the compiled MJCF.

    Attributes:
        scenario: The scenario the scene was generated from.
        gravity: Gravitational acceleration along -z [m/s^2].
        timestep: Simulation step [s].
        table_z: Height of the table top [m].
        hand_radius: Radius of the mocap hand spheres [m].
        vertex_radius: Radius of the belt's vertex spheres [m].
        edge_lengths: Rest length of each belt edge (vertex i to i + 1) [m].
        vertex_masses: Mass of each belt vertex [kg].
        rest_vertices: Belt vertex positions at rest on the table, (n, 3) [m].
        pulleys: Pulley 1 (driven, at the origin) and pulley 2 (on the tensioner).
        keypoints: The keypoint belt identified by pulling the MuJoCo belt.
    """

    scenario: Scenario
    gravity: float
    timestep: float
    table_z: float
    hand_radius: float
    vertex_radius: float
    edge_lengths: np.ndarray
    vertex_masses: np.ndarray
    rest_vertices: np.ndarray
    pulleys: tuple[Pulley, Pulley]
    keypoints: KeypointBeltParams

    @property
    def n_vertices(self) -> int:
        """Number of belt vertices."""
        return len(self.vertex_masses)

    @property
    def spacing(self) -> float:
        """Mean rest distance between neighbouring belt vertices [m]."""
        return self.belt_length / self.n_vertices

    @property
    def belt_length(self) -> float:
        """Rest length of the closed belt centre line (polygon of the vertices) [m]."""
        return math.fsum(self.edge_lengths)

    @property
    def belt_mass(self) -> float:
        """Total belt mass [kg]."""
        return math.fsum(self.vertex_masses)

    @property
    def expected_ratio(self) -> float:
        """Speed ratio omega2 / omega1 of an ideal belt: r1 / r2 (pitch radius = radius)."""
        return self.pulleys[0].radius / self.pulleys[1].radius

    @property
    def center_distance(self) -> float:
        """Distance of the pulley axes with the tensioner retracted [m]."""
        p1, p2 = self.pulleys
        return float(np.hypot(*(p2.center - p1.center)))

    def taut_length(self, distance: float) -> float:
        """Length of an open belt centre line around both pulleys at a centre distance.

        Args:
            distance: Centre distance of the pulleys [m].

        Returns:
            Centre-line length at radius r + vertex_radius on both pulleys [m].
        """
        rv = self.vertex_radius
        return open_belt_length(distance, self.pulleys[0].radius + rv, self.pulleys[1].radius + rv)

    def compile(self, grasp_vertices: tuple[int, ...] = ()) -> mujoco.MjModel:
        """The MuJoCo model of the scene with grasp connects on the given belt vertices."""
        return compile_scene(self.scenario, tuple(grasp_vertices))


def _geom_size(model: mujoco.MjModel, name: str) -> np.ndarray:
    try:
        return model.geom(name).size.copy()
    except KeyError as err:
        raise ModelError(f"belt scene has no geom {name!r}") from err


def _pulley(model: mujoco.MjModel, data: mujoco.MjData, name: str, table_z: float) -> Pulley:
    """A pulley's numbers from its core and flange cylinders (world poses at qpos0)."""
    core, flange = model.geom(f"{name}_core"), model.geom(f"{name}_flange")
    if not (core.type == flange.type == mujoco.mjtGeom.mjGEOM_CYLINDER):
        raise ModelError(f"pulley {name!r}: core and flange must be cylinders")
    zc, zf = data.geom_xpos[core.id][2], data.geom_xpos[flange.id][2]
    return Pulley(
        name=name,
        center=data.xpos[model.body(name).id][:2].copy(),
        radius=float(core.size[0]),
        flange_radius=float(flange.size[0]),
        core_top=float(zc + core.size[1] - table_z),
        flange_thickness=float(2.0 * flange.size[1]),
        flange_top=float(zf + flange.size[1] - table_z),
    )


def read_model(
    scenario: Scenario, model: mujoco.MjModel, keypoints: KeypointBeltParams
) -> BeltModel:
    """Read a compiled belt scene's numbers.

    Args:
        scenario: The scenario the scene was generated from.
        model: The compiled scene.
        keypoints: The keypoint belt identified on it (:func:`stretch_test`).

    Raises:
        ModelError: The scene lacks a part the task needs, or gravity is not along -z.
    """
    g = model.opt.gravity
    if model.nflex != 1 or abs(g[0]) + abs(g[1]) > 0 or not g[2] < 0:
        raise ModelError("belt scene needs exactly one flex and gravity along -z")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    radii = {float(_geom_size(model, h)[0]) for h in HANDS}
    if len(radii) != 1:
        raise ModelError(f"the hands {HANDS} must have one radius, got {sorted(radii)}")
    table = model.geom("table")
    table_z = float(data.geom_xpos[table.id][2] + table.size[2])
    adr, n = int(model.flex_vertadr[0]), int(model.flex_vertnum[0])
    edges = model.flexedge_length0[model.flex_edgeadr[0] : model.flex_edgeadr[0] + n]
    return BeltModel(
        scenario=scenario,
        gravity=float(-g[2]),
        timestep=float(model.opt.timestep),
        table_z=table_z,
        hand_radius=radii.pop(),
        vertex_radius=float(model.flex_radius[0]),
        edge_lengths=np.array(edges),
        vertex_masses=model.body_mass[model.flex_vertbodyid[adr : adr + n]].copy(),
        rest_vertices=data.flexvert_xpos.copy(),
        pulleys=(
            _pulley(model, data, "pulley1", table_z),
            _pulley(model, data, "pulley2", table_z),
        ),
        keypoints=keypoints,
    )


def load_model(scenario: Scenario) -> BeltModel:
    """Generate and compile a scenario's scene, read its numbers and identify the keypoint belt.

    Raises:
        ProblemError: The scenario cannot make a scene.
        ModelError: The compiled scene lacks a part the task needs.
        SimulationError: The stretch test diverged.
    """
    if not isinstance(scenario, Scenario):
        raise ProblemError(f"load_model needs a belt_drive Scenario, got {type(scenario)}")
    compiled = compile_scene(scenario)
    n_keys = N_KEYPOINTS if scenario.n_vertices % N_KEYPOINTS == 0 else 10
    return read_model(scenario, compiled, stretch_test(compiled, n_keys))
