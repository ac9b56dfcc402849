"""What to draw for an MJCF, read from MuJoCo's compiled model: geoms, flexes, colours, poses."""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from toolkit.errors import ModelError
from toolkit.viz.common import safe_name

_GEOM_KINDS = {
    mujoco.mjtGeom.mjGEOM_PLANE: "plane",
    mujoco.mjtGeom.mjGEOM_HFIELD: "hfield",
    mujoco.mjtGeom.mjGEOM_SPHERE: "sphere",
    mujoco.mjtGeom.mjGEOM_CAPSULE: "capsule",
    mujoco.mjtGeom.mjGEOM_ELLIPSOID: "ellipsoid",
    mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinder",
    mujoco.mjtGeom.mjGEOM_BOX: "box",
    mujoco.mjtGeom.mjGEOM_MESH: "mesh",
}
_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0])


@dataclass(frozen=True, eq=False)
class GeomSpec:
    """One drawable geom, in its body's frame.

    Attributes:
        name: Path element (the geom's name, or ``geom<id>``).
        geom_id: MuJoCo geom id.
        body: Name of the body carrying the geom.
        kind: "box", "sphere", "capsule", "cylinder", "ellipsoid", "plane", "mesh" or "hfield".
        size: MuJoCo's ``geom_size`` (half sizes / radii [m]).
        pos: Position in the body frame [m].
        quat: Orientation in the body frame (w, x, y, z).
        rgba: Colour and opacity in [0, 1] (the material's when the geom has one).
        vertices: Mesh vertices in the geom frame [m] ("mesh", "hfield"), else None.
        faces: Mesh triangles (indices into ``vertices``), else None.
    """

    name: str
    geom_id: int
    body: str
    kind: str
    size: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    rgba: np.ndarray
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class FlexSpec:
    """A MuJoCo flex whose vertices are bodies, drawn as spheres at vertices and tubes on edges.

    Attributes:
        name: Path element (the flex's name, or ``flex<id>``).
        vertex_bodies: Body name of each vertex.
        vertex_offsets: Vertex position in its body's frame [m] (zero for centred flexes).
        edges: (E, 2) vertex index pairs.
        radius: Vertex radius [m].
        rgba: Colour in [0, 1].
    """

    name: str
    vertex_bodies: tuple[str, ...]
    vertex_offsets: np.ndarray
    edges: np.ndarray
    radius: float
    rgba: np.ndarray


@dataclass(frozen=True, eq=False)
class SceneModel:
    """What to draw for one MJCF, read from MuJoCo's compiled model.

    Attributes:
        model: The compiled MuJoCo model.
        body_names: Path element of each body (index = MuJoCo body id).
        body_pos0: World position of each body at the initial configuration [m], (nbody, 3).
        body_quat0: World orientation of each body (w, x, y, z), (nbody, 4).
        geoms: The drawn geoms.
        flexes: The drawn flexes.
        skipped: Geoms or flexes not drawn, with the reason.
        bounds: World AABB (2, 3) of all drawn geoms except planes at the initial pose [m].
    """

    model: mujoco.MjModel
    body_names: tuple[str, ...]
    body_pos0: np.ndarray
    body_quat0: np.ndarray
    geoms: tuple[GeomSpec, ...]
    flexes: tuple[FlexSpec, ...]
    skipped: tuple[str, ...] = field(default=())
    bounds: np.ndarray = field(default_factory=lambda: np.zeros((2, 3)))

    def body_id(self, name: str) -> int:
        """Return the body id of a body path name (-1 when unknown)."""
        try:
            return self.body_names.index(name)
        except ValueError:
            return -1

    def moving_bodies(self) -> tuple[str, ...]:
        """Names of the bodies that carry something drawn and are not the world body."""
        names = {g.body for g in self.geoms}
        for fl in self.flexes:
            names.update(fl.vertex_bodies)
        return tuple(n for n in self.body_names[1:] if n in names)


def _load_model(model: str | os.PathLike | mujoco.MjModel) -> mujoco.MjModel:
    if isinstance(model, mujoco.MjModel):
        return model
    text = str(model)
    try:
        if text.lstrip().startswith("<"):
            return mujoco.MjModel.from_xml_string(text)
        path = Path(model)
        if not path.is_file():
            raise ModelError(f"no MJCF file at {path}")
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ModelError(f"MuJoCo cannot compile the model: {exc}") from exc


def _geom_rgba(m: mujoco.MjModel, g: int) -> np.ndarray:
    rgba = np.array(m.geom_rgba[g], dtype=float)
    mat = int(m.geom_matid[g])
    if mat >= 0 and np.allclose(rgba, _DEFAULT_RGBA):
        rgba = np.array(m.mat_rgba[mat], dtype=float)
    return rgba


def _mesh_arrays(m: mujoco.MjModel, mesh_id: int) -> tuple[np.ndarray, np.ndarray]:
    va, vn = int(m.mesh_vertadr[mesh_id]), int(m.mesh_vertnum[mesh_id])
    fa, fn = int(m.mesh_faceadr[mesh_id]), int(m.mesh_facenum[mesh_id])
    return np.array(m.mesh_vert[va : va + vn], dtype=float), np.array(
        m.mesh_face[fa : fa + fn], dtype=np.int64
    )


def _hfield_arrays(m: mujoco.MjModel, hf: int) -> tuple[np.ndarray, np.ndarray]:
    nrow, ncol = int(m.hfield_nrow[hf]), int(m.hfield_ncol[hf])
    sx, sy, sz, _ = m.hfield_size[hf]
    adr = int(m.hfield_adr[hf])
    z = np.array(m.hfield_data[adr : adr + nrow * ncol], dtype=float).reshape(nrow, ncol) * sz
    xs, ys = np.linspace(-sx, sx, ncol), np.linspace(-sy, sy, nrow)
    gx, gy = np.meshgrid(xs, ys)
    verts = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()])
    idx = np.arange(nrow * ncol).reshape(nrow, ncol)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    faces = np.concatenate(
        [np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)]
    )
    return verts, faces


def load_scene(
    model: str | os.PathLike | mujoco.MjModel,
    *,
    groups: tuple[int, ...] | None = (0, 1, 2),
    qpos: np.ndarray | None = None,
) -> SceneModel:
    """Read what to draw from an MJCF (path or XML string) or a compiled MuJoCo model.

    Every geom of every body in the visible ``groups`` (MuJoCo's viewer shows groups 0-2) with
    a non-zero alpha is drawn with its colour; meshes use the model's own vertices and faces.
    Flexes whose vertices are bodies (1D cables included) are drawn too.

    Args:
        model: MJCF file path, MJCF XML text, or a compiled ``mujoco.MjModel``.
        groups: Geom/flex groups to draw; None draws all groups.
        qpos: Configuration for the initial pose (default: the model's ``qpos0``) [m, rad].

    Returns:
        The scene description.
    """
    m = _load_model(model)
    d = mujoco.MjData(m)
    if qpos is not None:
        qpos = np.asarray(qpos, dtype=float).ravel()
        if qpos.shape != (m.nq,):
            raise ModelError(f"qpos has {qpos.size} values, the model has nq = {m.nq}")
        d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    mujoco.mj_flex(m, d)  # flex vertex positions (flexvert_xpos)
    body_names = _body_names(m)
    skipped, boxes = [], []
    geoms = _read_geoms(m, d, body_names, groups, skipped, boxes)
    flexes = _read_flexes(m, d, body_names, groups, skipped, boxes)
    if skipped:
        warnings.warn("not drawn: " + "; ".join(skipped), stacklevel=2)
    bounds = (
        np.stack([np.min([b[0] for b in boxes], 0), np.max([b[1] for b in boxes], 0)])
        if boxes
        else np.array([[-0.5, -0.5, 0.0], [0.5, 0.5, 0.5]])
    )
    return SceneModel(
        model=m,
        body_names=tuple(body_names),
        body_pos0=np.array(d.xpos),
        body_quat0=np.array(d.xquat),
        geoms=tuple(geoms),
        flexes=tuple(flexes),
        skipped=tuple(skipped),
        bounds=bounds,
    )


def _body_names(m: mujoco.MjModel) -> list[str]:
    """Unique path element per body (``body<id>`` for unnamed ones)."""
    body_names = []
    for b in range(m.nbody):
        name = safe_name(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or "", f"body{b}")
        body_names.append(name if name not in body_names else f"{name}_{b}")
    return body_names


def _read_geoms(m, d, body_names, groups, skipped: list, boxes: list) -> list[GeomSpec]:
    """The drawn geoms; appends the not drawn ones to ``skipped``, world AABBs to ``boxes``."""
    geoms, used = [], set()
    for g in range(m.ngeom):
        gname = safe_name(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "", f"geom{g}")
        if gname in used:
            gname = f"{gname}_{g}"
        used.add(gname)
        kind = _GEOM_KINDS.get(int(m.geom_type[g]))
        rgba = _geom_rgba(m, g)
        if groups is not None and int(m.geom_group[g]) not in groups:
            continue
        if rgba[3] <= 0.0:
            continue
        if kind is None:
            skipped.append(f"{gname}: geom type {int(m.geom_type[g])} is not drawn")
            continue
        verts = faces = None
        if kind == "mesh":
            verts, faces = _mesh_arrays(m, int(m.geom_dataid[g]))
        elif kind == "hfield":
            verts, faces = _hfield_arrays(m, int(m.geom_dataid[g]))
        geoms.append(
            GeomSpec(
                name=gname,
                geom_id=g,
                body=body_names[int(m.geom_bodyid[g])],
                kind=kind,
                size=np.array(m.geom_size[g], dtype=float),
                pos=np.array(m.geom_pos[g], dtype=float),
                quat=np.array(m.geom_quat[g], dtype=float),
                rgba=rgba,
                vertices=verts,
                faces=faces,
            )
        )
        if kind != "plane":
            centre, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
            rot = d.geom_xmat[g].reshape(3, 3)
            c = d.geom_xpos[g] + rot @ centre
            h = np.abs(rot) @ half
            boxes.append(np.stack([c - h, c + h]))
    return geoms


def _read_flexes(m, d, body_names, groups, skipped: list, boxes: list) -> list[FlexSpec]:
    """The drawn flexes (vertices on bodies); like :func:`_read_geoms`."""
    flexes = []
    for f in range(m.nflex):
        fname = safe_name(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_FLEX, f) or "", f"flex{f}")
        if groups is not None and int(m.flex_group[f]) not in groups:
            continue
        if int(m.flex_interp[f]) != 0:
            skipped.append(f"{fname}: interpolated flexes are not drawn")
            continue
        va, vn = int(m.flex_vertadr[f]), int(m.flex_vertnum[f])
        ea, en = int(m.flex_edgeadr[f]), int(m.flex_edgenum[f])
        vb = tuple(body_names[int(b)] for b in m.flex_vertbodyid[va : va + vn])
        offsets = np.zeros((vn, 3)) if m.flex_centered[f] else np.array(m.flex_vert[va : va + vn])
        flexes.append(
            FlexSpec(
                name=fname,
                vertex_bodies=vb,
                vertex_offsets=offsets,
                edges=np.array(m.flex_edge[ea : ea + en], dtype=np.int64),
                radius=float(m.flex_radius[f]),
                rgba=np.array(m.flex_rgba[f], dtype=float),
            )
        )
        r = float(m.flex_radius[f])
        pts = np.array(d.flexvert_xpos[va : va + vn])
        boxes.append(np.stack([pts.min(0) - r, pts.max(0) + r]))
    return flexes
