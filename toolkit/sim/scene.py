"""Scene editing through mujoco.MjSpec: load, add static boxes, set friction, compile."""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import mujoco
import numpy as np

from toolkit.errors import ModelError


def load_spec(path: str | os.PathLike) -> mujoco.MjSpec:
    """Parse an MJCF file into an editable spec.

    Raises:
        ModelError: If the file is missing or MuJoCo cannot parse it.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"scene {path} does not exist")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser message
        raise ModelError(f"cannot parse {path}: {exc}") from exc


def compile_spec(spec: mujoco.MjSpec, what: str = "scene") -> mujoco.MjModel:
    """Compile a spec into a model.

    Raises:
        ModelError: With MuJoCo's message if compilation fails.
    """
    try:
        return spec.compile()
    except Exception as exc:
        raise ModelError(f"cannot compile the {what}: {exc}") from exc


def _positive(mu: float, what: str) -> float:
    mu = float(mu)
    if not (np.isfinite(mu) and mu > 0):
        raise ModelError(f"{what} must be positive, got {mu}")
    return mu


def set_pair_friction(spec: mujoco.MjSpec, pair: str, mu: float) -> None:
    """Set both tangential frictions of an explicit contact pair to ``mu`` [-].

    Raises:
        ModelError: If the pair does not exist or mu is not positive.
    """
    mu = _positive(mu, f"friction of pair {pair!r}")
    p = spec.pair(pair)
    if p is None:
        raise ModelError(f"scene has no contact pair named {pair!r}")
    fr = np.array(p.friction, dtype=float)
    fr[0] = fr[1] = mu
    p.friction = fr


def set_sliding_friction(geoms: Iterable, mu: float) -> None:
    """Set the sliding friction (first friction entry) of spec geoms to ``mu`` [-].

    Raises:
        ModelError: If mu is not positive.
    """
    mu = _positive(mu, "sliding friction")
    for g in geoms:
        fr = np.array(g.friction, dtype=float)
        fr[0] = mu
        g.friction = fr


def add_box(
    spec: mujoco.MjSpec,
    name: str,
    half_size,
    pos,
    yaw: float = 0.0,
    default: str | None = None,
):
    """Add a static box geom to the world body.

    Args:
        spec: The spec to edit.
        name: Geom name.
        half_size: Half sizes (3,) [m].
        pos: Centre (3,) in the world [m].
        yaw: Rotation about the world z axis [rad].
        default: Default class the geom starts from (None: the main default).

    Returns:
        The new spec geom.

    Raises:
        ModelError: If the default class does not exist.
    """
    cls = spec.find_default(default) if default is not None else None
    if default is not None and cls is None:
        raise ModelError(f"scene has no default class {default!r}")
    g = spec.worldbody.add_geom(cls) if cls is not None else spec.worldbody.add_geom()
    g.name = name
    g.type = mujoco.mjtGeom.mjGEOM_BOX
    g.size = [float(v) for v in half_size]
    g.pos = [float(v) for v in pos]
    g.quat = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    return g


def geom_id(model: mujoco.MjModel, name: str) -> int:
    """Id of a named geom.

    Raises:
        ModelError: If the model has no geom of that name.
    """
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    if gid < 0:
        raise ModelError(f"model has no geom named {name!r}")
    return gid
