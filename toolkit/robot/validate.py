"""Number validation of robot models: finite, sane magnitudes, positive masses, valid inertias."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from toolkit.errors import ModelError

#: Largest magnitude accepted for any model number ([m], [kg], [kg m^2], [N m], ...).
MAX_MAGNITUDE = 1e8
_TEXT_ATTRS = {"name", "class", "childclass", "file", "model", "prefix", "content_type"}

# (MjModel array, object type for naming or None, what it is)
_ARRAYS = (
    ("body_pos", "body", "position [m]"),
    ("body_quat", "body", "orientation"),
    ("body_mass", "body", "mass [kg]"),
    ("body_ipos", "body", "centre of mass [m]"),
    ("body_inertia", "body", "principal inertia [kg m^2]"),
    ("jnt_pos", "joint", "anchor [m]"),
    ("jnt_axis", "joint", "axis"),
    ("jnt_range", "joint", "range"),
    ("dof_damping", "dof", "damping"),
    ("dof_armature", "dof", "armature"),
    ("geom_size", "geom", "size [m]"),
    ("geom_pos", "geom", "position [m]"),
    ("site_pos", "site", "position [m]"),
    ("actuator_gear", "actuator", "gear"),
    ("actuator_ctrlrange", "actuator", "control range"),
    ("qpos0", None, "reference configuration qpos0"),
    ("mesh_vert", None, "mesh vertices [m]"),
)


def check_xml_numbers(path: Path, seen: set[Path] | None = None) -> None:
    """Refuse NaN or infinite numbers written in an MJCF file or the files it includes.

    MuJoCo's parser accepts ``nan`` (it only warns) and may replace it silently, e.g. a NaN
    geom mass by a density-based one; this scan names the element and the attribute.
    """
    seen = set() if seen is None else seen
    path = path.resolve()
    if path in seen or not path.is_file():
        return
    seen.add(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"MJCF file {path} is not valid XML: {exc}") from exc
    check_element_numbers(root, f"MJCF file {path}")
    for inc in root.iter("include"):
        if inc.get("file"):
            check_xml_numbers(path.parent / inc.get("file"), seen)


def check_element_numbers(root: ET.Element, what: str) -> None:
    """Raise ModelError for the first numeric attribute of an XML tree with a NaN or inf."""
    for el in root.iter():
        for key, value in el.attrib.items():
            if key in _TEXT_ATTRS:
                continue
            try:
                nums = [float(t) for t in value.split()]
            except ValueError:
                continue
            if nums and not np.all(np.isfinite(nums)):
                name = f" name='{el.get('name')}'" if el.get("name") else ""
                raise ModelError(f"{what}: <{el.tag}{name}> {key}='{value}' is not finite")


def _name(m: mujoco.MjModel, kind: str | None, row: int) -> str:
    if kind is None:
        return ""
    if kind == "dof":
        kind, row = "joint", int(m.dof_jntid[row])
    obj = getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}")
    return f" of {kind} '{mujoco.mj_id2name(m, obj, row) or f'#{row}'}'"


def check_mujoco_numbers(m: mujoco.MjModel, what: str) -> None:
    """Refuse non-finite or absurd numbers in a compiled MuJoCo model, naming the element.

    Raises:
        ModelError: NaN/inf or a magnitude above MAX_MAGNITUDE in body, joint, geom, site,
            actuator or mesh data, gravity or the time step.
    """
    for attr, kind, desc in _ARRAYS:
        arr = np.asarray(getattr(m, attr), dtype=float)
        if arr.size == 0:
            continue
        flat = arr.reshape(len(arr), -1) if arr.ndim else arr.reshape(1, 1)
        bad = ~np.isfinite(flat) | (np.abs(flat) > MAX_MAGNITUDE)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise ModelError(
                f"{what}: {desc}{_name(m, kind, row)} is {flat[row].tolist()} "
                f"(not finite or above {MAX_MAGNITUDE:g})"
            )
    for desc, value in (("gravity", m.opt.gravity), ("timestep", [m.opt.timestep])):
        v = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(v)) or np.abs(v).max() > MAX_MAGNITUDE:
            raise ModelError(f"{what}: {desc} is {v.tolist()} (not finite or absurd)")


def check_pinocchio_numbers(model: pin.Model, what: str) -> None:
    """Refuse bad inertias, placements and joint parameters of a pin.Model (e.g. from a URDF).

    Every joint's inertia must be finite and below MAX_MAGNITUDE, with mass >= 0, a symmetric
    positive semi-definite rotational inertia about the centre of mass that satisfies the
    triangle inequality; every joint must move some mass or inertia.
    """
    for j in range(1, model.njoints):
        name = model.names[j]
        Y, P = model.inertias[j], model.jointPlacements[j]
        nums = np.r_[Y.mass, Y.lever, Y.inertia.ravel(), P.translation, P.rotation.ravel()]
        if not np.all(np.isfinite(nums)) or np.abs(nums).max() > MAX_MAGNITUDE:
            raise ModelError(
                f"{what}: joint '{name}' has a non-finite or absurd inertia or placement"
            )
        _check_inertia(Y, f"{what}: body of joint '{name}'")
    for desc in ("damping", "armature", "lowerPositionLimit", "upperPositionLimit"):
        v = np.asarray(getattr(model, desc), dtype=float)
        if np.isnan(v).any():
            raise ModelError(f"{what}: joint {desc} contains NaN: {v.tolist()}")
    for j in range(1, model.njoints):
        sub = list(model.subtrees[j])
        mass = sum(model.inertias[k].mass for k in sub)
        spin = sum(np.trace(model.inertias[k].inertia) for k in sub)
        if not (mass > 0 or spin > 0):
            raise ModelError(
                f"{what}: joint '{model.names[j]}' moves bodies without mass or inertia "
                f"(mass {mass:g} kg): its motion has no dynamics"
            )


def _check_inertia(Y: pin.Inertia, what: str) -> None:
    if Y.mass < 0:
        raise ModelError(f"{what}: negative mass {Y.mass:g} kg")
    I = np.asarray(Y.inertia, dtype=float)
    scale = max(np.abs(I).max(), 1e-12)
    if np.abs(I - I.T).max() > 1e-9 * scale:
        raise ModelError(f"{what}: rotational inertia is not symmetric: {I.tolist()}")
    ev = np.linalg.eigvalsh(I)
    if ev.min() < -1e-9 * scale:
        raise ModelError(f"{what}: rotational inertia is not positive definite (eigenvalues {ev})")
    if ev[0] + ev[1] < ev[2] - 1e-9 * scale:
        raise ModelError(
            f"{what}: principal inertias {ev} violate the triangle inequality (A + B >= C)"
        )
