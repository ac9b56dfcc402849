"""URDF robots as MuJoCo scenes: mesh paths, DAE conversion, locked joints, torque motors."""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from toolkit.errors import ModelError
from toolkit.robot.mjcf import compile_spec
from toolkit.robot.validate import check_element_numbers

#: Mesh formats MuJoCo reads itself; others (DAE, ...) are converted to STL with trimesh.
MUJOCO_MESHES = (".stl", ".obj", ".msh")


@dataclass
class UrdfScene:
    """A URDF robot as an MjSpec to which a table, objects and obstacles can be added.

    Attributes:
        spec: the MuJoCo spec (robot bodies named after the URDF links, joints after the URDF
            joints, one torque motor "<joint>_motor" per moving joint with |ctrl| <= effort).
        urdf: the URDF file.
        joints: the moving joints, in MuJoCo's qpos order.
        effort: effort limit [N m] or [N] of each moving joint (inf when the URDF has none).
        locked: joints made fixed (at zero).
        mesh_dir: directory of the meshes converted for MuJoCo (None if none was needed).
    """

    spec: mujoco.MjSpec
    urdf: Path
    joints: list[str]
    effort: np.ndarray
    locked: list[str] = field(default_factory=list)
    mesh_dir: Path | None = None

    def compile(self) -> mujoco.MjModel:
        """Compile the scene (ModelError naming the URDF if MuJoCo refuses it)."""
        return compile_spec(self.spec, f"the MuJoCo scene of URDF {self.urdf}")

    def robot(self, **kwargs):
        """The scene as a toolkit Robot (Robot.from_mjcf of the spec; q = MuJoCo's qpos).

        Call it before adding free objects for the arm alone (q = the arm's joints), or after
        for the whole scene (objects' free joints included, see Robot.q_from_qpos).
        """
        from toolkit.robot.model import Robot

        return Robot.from_mjcf(self.spec, **kwargs)

    def add_box(
        self,
        name: str,
        size: Sequence[float],
        pos: Sequence[float],
        *,
        quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
        mass: float | None = None,
        rgba: Sequence[float] = (0.6, 0.6, 0.6, 1.0),
        contype: int = 2,
        conaffinity: int = 3,
    ) -> mujoco.MjsBody:
        """Add a box body: fixed to the world (mass None, e.g. a table) or free (an object).

        Args:
            name: body and geom name.
            size: full side lengths [m].
            pos: world position of the centre [m].
            quat: world orientation (w, x, y, z).
            mass: mass [kg] of a free box; None for a fixed one.
            rgba: colour.
            contype: contact type bits (the robot's geoms have 1 / 0: the defaults 2 / 3 make
                the box touch the robot and other boxes; MuJoCo collides two geoms when
                contype1 & conaffinity2 or contype2 & conaffinity1).
            conaffinity: contact affinity bits.
        """
        body = self.spec.worldbody.add_body(name=name, pos=list(pos), quat=list(quat))
        if mass is not None:
            body.add_freejoint(name=f"{name}_free")
        geom = body.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[s / 2 for s in size],
            rgba=list(rgba),
            contype=contype,
            conaffinity=conaffinity,
        )
        if mass is not None:
            geom.mass = float(mass)
        return body


def _resolve(fname: str, urdf: Path, package_dirs: Sequence[Path]) -> Path:
    if fname.startswith("package://"):
        rel = fname[len("package://") :]
        candidates = [Path(d) / rel for d in package_dirs]
        # package://<pkg>/x also resolves against a directory holding <pkg>'s contents
        head, _, tail = rel.partition("/")
        candidates += [Path(d) / tail for d in package_dirs if Path(d).name == head]
        candidates.append(urdf.parent / rel)
    elif fname.startswith("file://"):
        candidates = [Path(fname[len("file://") :])]
    else:
        candidates = [urdf.parent / fname]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    raise ModelError(
        f"mesh '{fname}' of URDF {urdf} not found (searched {', '.join(map(str, candidates))})"
    )


def _convert(path: Path, out_dir: Path) -> Path:
    """A mesh MuJoCo cannot read, written as STL (trimesh; DAE needs pycollada)."""
    import trimesh

    key = hashlib.sha1(str(path).encode()).hexdigest()[:12]
    target = out_dir / f"{path.stem}_{key}.stl"
    if not target.is_file():
        try:
            mesh = trimesh.load(path, force="mesh")
        except Exception as exc:  # trimesh raises many types for bad or unknown files
            raise ModelError(f"cannot convert mesh {path} for MuJoCo: {exc}") from exc
        if len(getattr(mesh, "faces", ())) == 0:
            raise ModelError(f"mesh {path} has no triangles")
        tmp = target.with_suffix(".tmp")
        mesh.export(tmp, file_type="stl")
        os.replace(tmp, target)
    return target


def _lock(root: ET.Element, names: Sequence[str], urdf: Path) -> None:
    joints = {j.get("name"): j for j in root.findall("joint")}
    missing = [n for n in names if n not in joints]
    if missing:
        raise ModelError(f"cannot lock unknown joints {missing} of URDF {urdf}")
    for n in names:
        j = joints[n]
        j.set("type", "fixed")
        for tag in ("mimic", "limit", "axis", "dynamics", "safety_controller", "calibration"):
            for e in j.findall(tag):
                j.remove(e)
    mimic = [j.get("name") for j in root.findall("joint") if j.find("mimic") is not None]
    if mimic:
        raise ModelError(
            f"URDF {urdf} has mimic joints {mimic}, which the toolkit does not support: pass "
            "them in lock_joints"
        )


def _moving_joints(root: ET.Element) -> tuple[list[str], dict[str, float]]:
    names, effort = [], {}
    for j in root.findall("joint"):
        if j.get("type") in ("revolute", "continuous", "prismatic"):
            names.append(j.get("name"))
            lim = j.find("limit")
            e = float(lim.get("effort", "inf")) if lim is not None else np.inf
            effort[j.get("name")] = e if e > 0 else np.inf
        elif j.get("type") not in ("fixed", None):
            raise ModelError(
                f"URDF joint '{j.get('name')}' of type {j.get('type')} is not supported"
            )
    return names, effort


def urdf_to_mujoco(
    urdf: str | os.PathLike,
    package_dirs: Sequence[str | os.PathLike] = (),
    *,
    lock_joints: Sequence[str] = (),
    armature: float | Mapping[str, float] = 0.0,
    motors: bool = True,
    base_pos: Sequence[float] = (0.0, 0.0, 0.0),
    base_quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    contype: int = 1,
    conaffinity: int = 0,
    timestep: float = 0.002,
    mesh_dir: str | os.PathLike | None = None,
) -> UrdfScene:
    """Turn a URDF into a MuJoCo scene (MjSpec) with its collision meshes and torque motors.

    ``package://`` mesh paths are resolved through ``package_dirs``; STL/OBJ collision meshes
    are used as they are, other formats (DAE, ...) converted to STL with trimesh. Visual
    elements are discarded (load the URDF with Robot.from_urdf for meshcat visuals). Joint
    limits and damping come from the URDF (MuJoCo's URDF reader), armature from ``armature``;
    every moving joint gets a motor with gear 1 and ``|ctrl| <= effort``. All links stay
    separate bodies (fusestatic off) so frames of fixed links (hand, tool) remain bodies.

    Args:
        urdf: the URDF file.
        package_dirs: directories holding the packages of package:// paths.
        lock_joints: joints made fixed at zero (mimic joints such as gripper fingers must be).
        armature: rotor inertia [kg m^2] of every moving joint, or per joint name.
        motors: add the torque motors.
        base_pos: world position [m] of the root link.
        base_quat: world orientation (w, x, y, z) of the root link.
        contype: contact type of the robot's geoms (1: with conaffinity 0 the robot never
            touches itself but touches geoms of conaffinity 1, e.g. UrdfScene.add_box's).
        conaffinity: contact affinity of the robot's geoms.
        timestep: simulation time step [s].
        mesh_dir: where converted meshes are written (default: a new temporary directory).

    Raises:
        ModelError: missing file or mesh, bad numbers, unsupported or mimic joints, a mesh
            that cannot be converted, or MuJoCo refusing the result (the URDF is named).
    """
    urdf = Path(urdf)
    if not urdf.is_file():
        raise ModelError(f"URDF file not found: {urdf}")
    try:
        root = ET.parse(urdf).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"URDF {urdf} is not valid XML: {exc}") from exc
    check_element_numbers(root, f"URDF {urdf}")
    _lock(root, lock_joints, urdf)
    joints, effort = _moving_joints(root)
    for link in root.findall("link"):
        for vis in link.findall("visual"):
            link.remove(vis)
    dirs, out_dir = [Path(d) for d in package_dirs], None
    for mesh in root.iter("mesh"):
        path = _resolve(mesh.get("filename", ""), urdf, dirs)
        if path.suffix.lower() not in MUJOCO_MESHES:
            if out_dir is None:
                out_dir = Path(mesh_dir or tempfile.mkdtemp(prefix="toolkit_meshes_"))
                out_dir.mkdir(parents=True, exist_ok=True)
            path = _convert(path, out_dir)
        mesh.set("filename", str(path))
    for old in root.findall("mujoco"):
        root.remove(old)
    extra = ET.SubElement(root, "mujoco")
    ET.SubElement(extra, "compiler", discardvisual="true", fusestatic="false", strippath="false")
    try:
        spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    except (ValueError, RuntimeError) as exc:
        raise ModelError(f"MuJoCo cannot read URDF {urdf}: {exc}") from exc
    base = (base_pos, base_quat)
    _finish(spec, joints, effort, armature, motors, base, contype, conaffinity, timestep)
    eff = np.array([effort[n] for n in joints])
    return UrdfScene(spec, urdf, joints, eff, list(lock_joints), out_dir)


def _finish(spec, joints, effort, armature, motors, base, contype, conaffinity, dt) -> None:
    spec.option.timestep = float(dt)
    bodies = [b for b in spec.worldbody.bodies]
    if bodies:
        bodies[0].pos = list(base[0])
        quat = np.asarray(base[1], dtype=float)
        if quat.shape != (4,) or not np.all(np.isfinite(quat)) or np.linalg.norm(quat) == 0:
            raise ModelError(f"base_quat must be 4 finite numbers (w, x, y, z), got {base[1]}")
        bodies[0].quat = list(quat / np.linalg.norm(quat))
    for j in spec.joints:
        a = armature.get(j.name, 0.0) if isinstance(armature, Mapping) else armature
        j.armature = float(a)
    for g in spec.geoms:
        g.contype, g.conaffinity = int(contype), int(conaffinity)
    if not motors:
        return
    for name in joints:
        act = spec.add_actuator(name=f"{name}_motor", target=name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_motor()
        if np.isfinite(effort[name]):
            act.ctrllimited = 1
            act.ctrlrange = [-effort[name], effort[name]]


def name_geoms(spec: mujoco.MjSpec) -> None:
    """Name every unnamed geom ``<body>_<k>`` (k counting the body's unnamed geoms from 0).

    URDF collision elements have no names; named geoms can be watched, audited and attached
    under a prefix.
    """
    count: dict[str, int] = {}
    for g in spec.geoms:
        if not g.name:
            body = g.parent.name
            g.name = f"{body}_{count.get(body, 0)}"
            count[body] = count.get(body, 0) + 1


def example_robot_urdf(relative: str) -> tuple[Path, Path]:
    """A URDF shipped by example-robot-data and the share directory of its package:// paths.

    Args:
        relative: the URDF's path under ``example-robot-data/robots/``, e.g.
            ``"panda_description/urdf/panda.urdf"``.

    Raises:
        ModelError: example-robot-data is not installed or has no such file.
    """
    import importlib.metadata

    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelError("example-robot-data is not installed (pip install it)") from exc
    share = Path(dist.locate_file("cmeel.prefix/share"))
    urdf = share / "example-robot-data" / "robots" / relative
    if not urdf.is_file():
        raise ModelError(f"example-robot-data has no URDF at {urdf}")
    return urdf, share
