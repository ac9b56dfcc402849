"""Pusher-slider world in MuJoCo: load the MJCF, add obstacles via MjSpec, read physical numbers."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from tasks.models import path as model_path
from toolkit.errors import GeometryError, ModelError
from toolkit.fileio import atomic_write_text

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
class Obstacle:
    """A static box obstacle on the table.

    Attributes:
        x: Centre x [m].
        y: Centre y [m].
        half_x: Half size along the obstacle's own x axis [m].
        half_y: Half size along its y axis [m]; equal to half_x when None (a square).
        yaw: Orientation about z [rad].
    """

    x: float
    y: float
    half_x: float
    half_y: float | None = None
    yaw: float = 0.0

    def __post_init__(self) -> None:
        hy = self.half_x if self.half_y is None else self.half_y
        object.__setattr__(self, "half_y", float(hy))
        vals = (self.x, self.y, self.half_x, self.half_y, self.yaw)
        if not all(np.isfinite(v) for v in vals):
            raise GeometryError(f"obstacle has non-finite values: {vals}")
        if self.half_x <= 0 or self.half_y <= 0:
            raise GeometryError(
                f"obstacle half sizes must be positive, got {self.half_x}, {self.half_y}"
            )

    def vertices(self) -> np.ndarray:
        """Return the 4 footprint corners in the world, counter-clockwise, shape (4, 2) [m]."""
        return box_vertices((self.x, self.y, self.yaw), self.half_x, self.half_y)


def box_vertices(pose: tuple[float, float, float], hx: float, hy: float) -> np.ndarray:
    """Return the corners of a rectangle of half sizes (hx, hy) at a planar pose, (4, 2) [m]."""
    x, y, th = pose
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    c, s = np.cos(th), np.sin(th)
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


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


def _geom_id(model: mujoco.MjModel, name: str) -> int:
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    if gid < 0:
        raise ModelError(f"pusher-slider model has no geom named {name!r}")
    return gid


def _in_subtree(model: mujoco.MjModel, b: int, root: int) -> bool:
    while b > 0:
        if b == root:
            return True
        b = int(model.body_parentid[b])
    return b == root


def read_slider_params(model: mujoco.MjModel) -> SliderParams:
    """Read the slider's and pusher's physical numbers from a compiled model.

    Args:
        model: A compiled pusher-slider model (see models/pusher_slider/scene.xml).

    Returns:
        The parameters the planner must use to describe this very model.

    Raises:
        ModelError: If a named element is missing or the support is inconsistent.
    """
    box = _geom_id(model, SLIDER_GEOM)
    tip = _geom_id(model, PUSHER_GEOM)
    table = _geom_id(model, TABLE_GEOM)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, SLIDER_BODY)
    if body < 0 or model.geom_bodyid[box] != body:
        raise ModelError(f"geom {SLIDER_GEOM!r} must belong to body {SLIDER_BODY!r}")
    sup = [
        g
        for g in range(model.ngeom)
        if _in_subtree(model, int(model.geom_bodyid[g]), body)
        and (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith(SUPPORT_PREFIX)
    ]
    if len(sup) < 3:
        raise ModelError(f"slider needs at least 3 support geoms, found {len(sup)}")
    frictions = {float(model.geom_friction[g, 0]) for g in sup}
    if len(frictions) != 1:
        raise ModelError(f"support geoms have different frictions {sorted(frictions)}")
    if any(model.geom_priority[g] != model.geom_priority[table] for g in sup):
        raise ModelError("support geoms and table must have equal priority (max friction mix)")
    mu_ground = max(frictions.pop(), float(model.geom_friction[table, 0]))
    pair = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PAIR, PUSHER_PAIR)
    if pair < 0:
        raise ModelError(f"pusher-slider model has no contact pair named {PUSHER_PAIR!r}")
    names = {model.pair_geom1[pair], model.pair_geom2[pair]}
    if names != {box, tip}:
        raise ModelError(f"pair {PUSHER_PAIR!r} must join {PUSHER_GEOM!r} and {SLIDER_GEOM!r}")
    legs = model.geom_bodyid[sup]
    xy = model.geom_pos[sup, :2] + np.where((legs != body)[:, None], model.body_pos[legs, :2], 0)
    z = (
        model.geom_pos[sup, 2]
        - model.geom_size[sup, 0]
        + np.where(legs != body, model.body_pos[legs, 2], 0)
    )
    if np.ptp(z) > 1e-9:
        raise ModelError("support spheres do not all touch one plane")
    return SliderParams(
        half_x=float(model.geom_size[box, 0]),
        half_y=float(model.geom_size[box, 1]),
        half_z=float(model.geom_size[box, 2]),
        mass=float(model.body_subtreemass[body]),
        mu_ground=mu_ground,
        mu_pusher=float(model.pair_friction[pair, 0]),
        pusher_radius=float(model.geom_size[tip, 0]),
        support=np.array(xy, dtype=float),
        gravity=float(np.linalg.norm(model.opt.gravity)),
    )


class PushingScene:
    """The pusher-slider MJCF with the obstacles to plan around, edited through mujoco.MjSpec.

    Planner and simulator share this one object: `params` gives the planner its numbers,
    `model` is what MuJoCo simulates, `obstacles` is what both avoid.

    Args:
        path: MJCF file to start from (the shipped scene by default).
        obstacles: Box obstacles to add as static geoms.
        mu_pusher: Override of the pusher-slider pair friction [-] (None keeps the file's).
        mu_ground: Override of the slider-table friction [-] (None keeps the file's).
        support_grid: Replace the support spheres by an n x n grid (None keeps the file's).
        support_extent: Fraction of the slider footprint the grid spans (cell centres), (0, 1].

    Raises:
        ModelError: If the file is missing or is not a pusher-slider model.
        GeometryError: If an obstacle is malformed.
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
        if not self.path.is_file():
            raise ModelError(f"pusher-slider scene {self.path} does not exist")
        try:
            self.spec = mujoco.MjSpec.from_file(str(self.path))
        except Exception as exc:  # mujoco raises ValueError with the parser message
            raise ModelError(f"cannot parse {self.path}: {exc}") from exc
        self.obstacles = tuple(obstacles)
        if mu_pusher is not None:
            self._set_pair_friction(float(mu_pusher))
        if mu_ground is not None:
            self._set_ground_friction(float(mu_ground))
        if support_grid is not None:
            self._set_support_grid(int(support_grid), float(support_extent))
        for i, ob in enumerate(self.obstacles):
            self._add_obstacle(i, ob)
        try:
            self.model = self.spec.compile()
        except Exception as exc:
            raise ModelError(f"cannot compile the pusher-slider scene: {exc}") from exc
        self.params = read_slider_params(self.model)

    def _set_pair_friction(self, mu: float) -> None:
        if not (np.isfinite(mu) and mu > 0):
            raise ModelError(f"pusher friction must be positive, got {mu}")
        pair = self.spec.pair(PUSHER_PAIR)
        if pair is None:
            raise ModelError(f"scene has no contact pair named {PUSHER_PAIR!r}")
        fr = np.array(pair.friction, dtype=float)
        fr[0] = fr[1] = mu
        pair.friction = fr

    def _support_geoms(self) -> list:
        body = self.spec.body(SLIDER_BODY)
        if body is None:
            raise ModelError(f"scene has no body named {SLIDER_BODY!r}")
        return [g for g in body.find_all("geom") if g.name.startswith(SUPPORT_PREFIX)]

    def _set_ground_friction(self, mu: float) -> None:
        if not (np.isfinite(mu) and mu > 0):
            raise ModelError(f"ground friction must be positive, got {mu}")
        for g in [*self._support_geoms(), self.spec.geom(TABLE_GEOM)]:
            fr = np.array(g.friction, dtype=float)
            fr[0] = mu
            g.friction = fr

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
        g = self.spec.worldbody.add_geom(self.spec.find_default("obstacle"))
        g.name = f"{OBSTACLE_PREFIX}{i}"
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = [ob.half_x, ob.half_y, OBSTACLE_HEIGHT / 2]
        g.pos = [ob.x, ob.y, OBSTACLE_HEIGHT / 2]
        g.quat = [np.cos(ob.yaw / 2), 0.0, 0.0, np.sin(ob.yaw / 2)]

    def obstacle_geom_ids(self) -> list[int]:
        """Return the MuJoCo geom ids of the obstacles, in the order given."""
        return [_geom_id(self.model, f"{OBSTACLE_PREFIX}{i}") for i in range(len(self.obstacles))]

    def to_xml(self) -> str:
        """Return the MJCF of this scene, obstacles included."""
        return self.spec.to_xml()

    def write(self, path: str | os.PathLike) -> Path:
        """Write this scene's MJCF atomically (obstacles included); return the path."""
        return atomic_write_text(path, self.to_xml())


def polygon_distance(p: np.ndarray, q: np.ndarray) -> float:
    """Signed distance between two convex polygons (negative: penetration depth) [m].

    Args:
        p: Vertices of the first polygon, (n, 2), in order.
        q: Vertices of the second polygon, (m, 2), in order.
    """
    p, q = np.asarray(p, float), np.asarray(q, float)
    depth = np.inf
    for poly in (p, q):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        for nrm in normals:
            a, b = p @ nrm, q @ nrm
            overlap = min(a.max() - b.min(), b.max() - a.min())
            if overlap <= 0:
                return _separated_distance(p, q)
            depth = min(depth, overlap)
    return -float(depth)


def _separated_distance(p: np.ndarray, q: np.ndarray) -> float:
    best = np.inf
    for a, b in ((p, q), (q, p)):
        seg0, seg1 = b, np.roll(b, -1, axis=0)
        d = seg1 - seg0
        for x in a:
            lam = np.clip(np.einsum("ij,ij->i", x - seg0, d) / np.einsum("ij,ij->i", d, d), 0, 1)
            best = min(best, float(np.min(np.linalg.norm(x - (seg0 + lam[:, None] * d), axis=1))))
    return best
