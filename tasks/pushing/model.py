"""Pusher-slider model: the MJCF scene with obstacles (MjSpec) and the numbers read from it."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from tasks.models import path as model_path
from toolkit.errors import GeometryError, ModelError
from toolkit.fileio import atomic_write_text
from toolkit.geometry.shapes import Obstacle
from toolkit.sim.scene import (
    add_box,
    compile_spec,
    geom_id,
    load_spec,
    set_pair_friction,
    set_sliding_friction,
)

DEFAULT_SCENE = model_path("pusher_slider")
"""The shipped scene: the one source of the slider's size, mass, support and friction."""

SLIDER_BODY = "slider"
SLIDER_GEOM = "slider_box"
PUSHER_BODY = "pusher"
PUSHER_GEOM = "pusher_tip"
PUSHER_PAIR = "pusher_slider"
TABLE_GEOM = "table"
SUPPORT_PREFIX = "support"
OBSTACLE_PREFIX = "obstacle_"
SLIDER_JOINTS = ("slider_x", "slider_y", "slider_z", "slider_yaw")
PUSHER_JOINTS = ("pusher_x", "pusher_y")
PUSHER_ACTUATORS = ("pusher_x_pos", "pusher_y_pos", "pusher_x_vel", "pusher_y_vel")
OBSTACLE_HEIGHT = 0.1
"""Full height of obstacle boxes [m]: tall, so that no contact normal points along z."""


@dataclass(frozen=True)
class SliderParams:
    """Physical numbers of the pusher-slider, as read from the compiled MuJoCo model.

    Attributes:
        half_x: Slider half length along its x axis [m].
        half_y: Slider half width along its y axis [m].
        half_z: Slider half height [m].
        mass: Slider mass [kg].
        mu_ground: Slider-table friction coefficient (MuJoCo's mixed value) [-].
        mu_pusher: Pusher-slider friction coefficient (contact pair, horizontal tangent) [-].
        pusher_radius: Radius of the round pusher tip [m].
        support: Support points under the slider in its frame, shape (n, 2) [m].
        gravity: Magnitude of gravity [m/s^2].
    """

    half_x: float
    half_y: float
    half_z: float
    mass: float
    mu_ground: float
    mu_pusher: float
    pusher_radius: float
    support: np.ndarray = field(repr=False)
    gravity: float = 9.81

    @property
    def c(self) -> float:
        """Limit-surface ratio m_max / f_max for equal loads on the support points [m]."""
        return float(np.mean(np.linalg.norm(self.support, axis=1)))

    @property
    def f_max(self) -> float:
        """Largest friction force of the table on the slider, mu_g m g [N]."""
        return self.mu_ground * self.mass * self.gravity


def _in_subtree(model: mujoco.MjModel, b: int, root: int) -> bool:
    while b > 0:
        if b == root:
            return True
        b = int(model.body_parentid[b])
    return b == root


def _support_geoms(model: mujoco.MjModel, body: int) -> list[int]:
    """Ids of the support geoms (named support*) in the slider's subtree."""
    return [
        g
        for g in range(model.ngeom)
        if _in_subtree(model, int(model.geom_bodyid[g]), body)
        and (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith(SUPPORT_PREFIX)
    ]


def _ground_friction(model: mujoco.MjModel, sup: list[int], table: int) -> float:
    """Slider-table friction as MuJoCo mixes it (maximum of equal-priority geoms) [-]."""
    if len(sup) < 3:
        raise ModelError(f"slider needs at least 3 support geoms, found {len(sup)}")
    frictions = {float(model.geom_friction[g, 0]) for g in sup}
    if len(frictions) != 1:
        raise ModelError(f"support geoms have different frictions {sorted(frictions)}")
    if any(model.geom_priority[g] != model.geom_priority[table] for g in sup):
        raise ModelError("support geoms and table must have equal priority (max friction mix)")
    return max(frictions.pop(), float(model.geom_friction[table, 0]))


def _support_points(model: mujoco.MjModel, sup: list[int], body: int) -> np.ndarray:
    """Support points (n, 2) in the slider frame [m]; they must touch one plane."""
    legs = model.geom_bodyid[sup]
    xy = model.geom_pos[sup, :2] + np.where((legs != body)[:, None], model.body_pos[legs, :2], 0)
    z = (
        model.geom_pos[sup, 2]
        - model.geom_size[sup, 0]
        + np.where(legs != body, model.body_pos[legs, 2], 0)
    )
    if np.ptp(z) > 1e-9:
        raise ModelError("support spheres do not all touch one plane")
    return np.array(xy, dtype=float)


def read_slider_params(model: mujoco.MjModel) -> SliderParams:
    """Read the slider's and pusher's physical numbers from a compiled model.

    Args:
        model: A compiled pusher-slider model (see models/pusher_slider/scene.xml).

    Returns:
        The parameters the planner must use to describe this very model.

    Raises:
        ModelError: If a named element is missing or the support is inconsistent.
    """
    box, tip, table = (geom_id(model, n) for n in (SLIDER_GEOM, PUSHER_GEOM, TABLE_GEOM))
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, SLIDER_BODY)
    if body < 0 or model.geom_bodyid[box] != body:
        raise ModelError(f"geom {SLIDER_GEOM!r} must belong to body {SLIDER_BODY!r}")
    sup = _support_geoms(model, body)
    mu_ground = _ground_friction(model, sup, table)
    pair = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PAIR, PUSHER_PAIR)
    if pair < 0:
        raise ModelError(f"pusher-slider model has no contact pair named {PUSHER_PAIR!r}")
    if {model.pair_geom1[pair], model.pair_geom2[pair]} != {box, tip}:
        raise ModelError(f"pair {PUSHER_PAIR!r} must join {PUSHER_GEOM!r} and {SLIDER_GEOM!r}")
    return SliderParams(
        half_x=float(model.geom_size[box, 0]),
        half_y=float(model.geom_size[box, 1]),
        half_z=float(model.geom_size[box, 2]),
        mass=float(model.body_subtreemass[body]),
        mu_ground=mu_ground,
        mu_pusher=float(model.pair_friction[pair, 0]),
        pusher_radius=float(model.geom_size[tip, 0]),
        support=_support_points(model, sup, body),
        gravity=float(np.linalg.norm(model.opt.gravity)),
    )


class PushingScene:
    """The pusher-slider MJCF with the obstacles to plan around, edited through mujoco.MjSpec.

    Planner and simulator share this one object: `params` gives the planner its numbers,
    `model` is what MuJoCo simulates, `obstacles` is what both avoid.

    Args:
        path: MJCF file to start from (the shipped scene by default).
        obstacles: Upright box obstacles (toolkit.geometry Obstacle) to add as static geoms.
        mu_pusher: Override of the pusher-slider pair friction [-] (None keeps the file's).
        mu_ground: Override of the slider-table friction [-] (None keeps the file's).
        support_grid: Replace the support spheres by an n x n grid (None keeps the file's).
        support_extent: Fraction of the slider footprint the grid spans (cell centres), (0, 1].

    Raises:
        ModelError: If the file is missing or is not a pusher-slider model.
        GeometryError: If an obstacle is not an upright box Obstacle.
    """

    def __init__(
        self,
        path: str | os.PathLike | None = None,
        obstacles: list[Obstacle] | tuple[Obstacle, ...] = (),
        mu_pusher: float | None = None,
        mu_ground: float | None = None,
        support_grid: int | None = None,
        support_extent: float = 1.0,
    ) -> None:
        self.path = Path(path) if path is not None else DEFAULT_SCENE
        self.spec = load_spec(self.path)
        self.obstacles = tuple(obstacles)
        if mu_pusher is not None:
            set_pair_friction(self.spec, PUSHER_PAIR, mu_pusher)
        if mu_ground is not None:
            set_sliding_friction([*self._support_geoms(), self.spec.geom(TABLE_GEOM)], mu_ground)
        if support_grid is not None:
            self._set_support_grid(int(support_grid), float(support_extent))
        for i, ob in enumerate(self.obstacles):
            self._add_obstacle(i, ob)
        self.model = compile_spec(self.spec, "pusher-slider scene")
        self.params = read_slider_params(self.model)

    def _support_geoms(self) -> list:
        body = self.spec.body(SLIDER_BODY)
        if body is None:
            raise ModelError(f"scene has no body named {SLIDER_BODY!r}")
        return [g for g in body.find_all("geom") if g.name.startswith(SUPPORT_PREFIX)]

    def _set_support_grid(self, n: int, extent: float) -> None:
        """Replace the sprung support legs by an n x n grid, keeping the total slider mass."""
        if n < 2 or not (0 < extent <= 1):
            raise ModelError(f"support grid needs n >= 2 and 0 < extent <= 1, got {n}, {extent}")
        slider = self.spec.body(SLIDER_BODY)
        legs = [b for b in slider.bodies if b.name.startswith("leg_")]
        if not legs:
            raise ModelError("scene has no support legs (bodies leg_*) to replace")
        box = self.spec.geom(SLIDER_GEOM)
        total = float(box.mass) + sum(float(g.mass) for g in self._support_geoms())
        leg_mass = float(self._support_geoms()[0].mass)
        hx, hy = float(box.size[0]), float(box.size[1])
        for b in legs:
            self.spec.delete(b)
        default = self.spec.find_default("support")
        u = ((np.arange(n) + 0.5) / n * 2 - 1) * extent
        for i, ux in enumerate(u):
            for j, uy in enumerate(u):
                leg = slider.add_body(name=f"leg_{i}{j}", pos=[ux * hx, uy * hy, 0.0])
                leg.add_joint(default, name=f"leg_{i}{j}")
                leg.add_geom(default, name=f"{SUPPORT_PREFIX}_{i}{j}")
        box.mass = total - n * n * leg_mass
        if box.mass <= 0:
            raise ModelError(f"{n}x{n} support legs weigh more than the slider ({total} kg)")

    def _add_obstacle(self, i: int, ob: Obstacle) -> None:
        if not isinstance(ob, Obstacle):
            raise GeometryError(f"obstacle {i} must be an Obstacle, got {type(ob).__name__}")
        c, half, yaw = ob.planar_footprint()
        h = OBSTACLE_HEIGHT / 2
        add_box(self.spec, f"{OBSTACLE_PREFIX}{i}", [half[0], half[1], h], [c[0], c[1], h],
                yaw, default="obstacle")  # fmt: skip

    def obstacle_geom_ids(self) -> list[int]:
        """Return the MuJoCo geom ids of the obstacles, in the order given."""
        return [geom_id(self.model, f"{OBSTACLE_PREFIX}{i}") for i in range(len(self.obstacles))]

    def to_xml(self) -> str:
        """Return the MJCF of this scene, obstacles included."""
        return self.spec.to_xml()

    def write(self, path: str | os.PathLike) -> Path:
        """Write this scene's MJCF atomically (obstacles included); return the path."""
        return atomic_write_text(path, self.to_xml())


def load_model(
    scenario,
    *,
    path: str | os.PathLike | None = None,
    mu_pusher: float | None = None,
    mu_ground: float | None = None,
    support_grid: int | None = None,
) -> PushingScene:
    """The MuJoCo scene of a scenario (its obstacles added); ``.params`` holds its numbers.

    Args:
        scenario: The scenario (:class:`tasks.pushing.scenarios.Scenario`; this module does
            not import it: the scenarios draw random tasks on this module's scene). Only its
            ``obstacles`` are read.
        path: Another scene file (default: the shipped ``models/pushing/scene.xml``).
        mu_pusher: Pusher-slider friction replacing the file's [-].
        mu_ground: Slider-table friction replacing the file's [-].
        support_grid: Support points per side under the slider replacing the file's.
    """
    return PushingScene(path, scenario.obstacles, mu_pusher=mu_pusher, mu_ground=mu_ground,
                        support_grid=support_grid)  # fmt: skip
