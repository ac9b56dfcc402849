"""MJCF through MuJoCo's own compiler: MjSpec loading, naming, and refusal of what is not rigid."""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from toolkit.errors import ModelError
from toolkit.robot.actuators import unsupported as unsupported_actuators
from toolkit.robot.equality import KINDS as EQ_KINDS
from toolkit.robot.source import load_source
from toolkit.robot.tendons import is_fixed
from toolkit.robot.validate import check_element_numbers, check_xml_numbers

#: Parts of a MuJoCo model the toolkit's robot model may not represent; unsupported ones are
#: refused unless ignored with ``ignore=(...)`` (MuJoCo still simulates them). "frictionloss"
#: is never refused (it is read as data); ignoring it sets the robot's dry friction to zero.
IGNORABLE = (
    "tendon", "equality", "flex", "actuator", "hfield", "stiffness", "frictionloss", "gravcomp",
    "fluid", "mocap",
)  # fmt: skip


def load_spec(
    source: str | os.PathLike | mujoco.MjSpec, base_dir: str | os.PathLike | None = None
) -> tuple[mujoco.MjSpec, str, Path | None]:
    """Parse an MJCF file, MJCF text or an MjSpec (copied) into a spec MuJoCo can compile.

    Includes, default classes, childclass, meshdir/assetdir, frames, replicate, angle units,
    eulerseq, fromto and autolimits are resolved by MuJoCo. Unnamed bodies and joints get
    names (``body<k>``, ``<body>_joint<k>``), unnamed geoms ``<body>_geom<k>``, so that both
    models agree on them.

    Returns:
        The spec, a description of the source for messages, and the file path (or None).

    Raises:
        ModelError: missing file, malformed XML, a missing include or asset (naming the file).
    """
    if isinstance(source, mujoco.MjSpec):
        spec, what, path = source.copy(), "the MjSpec", None
    elif isinstance(source, str) and source.lstrip().startswith("<"):
        src = load_source(source, base_dir)  # absolute include and asset paths
        what, path = "the MJCF string", None
        check_element_numbers(ET.fromstring(src.xml), what)
        spec = _parse(lambda: mujoco.MjSpec.from_string(src.xml), what)
    else:
        path = Path(source)
        if not path.is_file():
            raise ModelError(f"MJCF file not found: {path}")
        what = f"MJCF file {path}"
        check_xml_numbers(path)
        spec = _parse(lambda: mujoco.MjSpec.from_file(str(path)), what)
    _name_unnamed(spec)
    return spec, what, path


def _parse(fn, what: str) -> mujoco.MjSpec:
    try:
        return fn()
    except (ValueError, RuntimeError) as exc:
        raise ModelError(f"MuJoCo cannot read {what}: {exc}") from exc


def compile_spec(spec: mujoco.MjSpec, what: str) -> mujoco.MjModel:
    """Compile a spec; any MuJoCo error becomes a ModelError naming the source."""
    try:
        return spec.compile()
    except (ValueError, RuntimeError) as exc:
        raise ModelError(f"MuJoCo cannot compile {what}: {exc}") from exc


def _name_unnamed(spec: mujoco.MjSpec) -> None:
    used = {e.name for e in list(spec.bodies) + list(spec.joints) + list(spec.geoms) if e.name}

    def fresh(base: str) -> str:
        k, name = 0, base
        while name in used:
            k += 1
            name = f"{base}_{k}"
        used.add(name)
        return name

    for i, body in enumerate(spec.bodies):
        if not body.name:
            body.name = fresh(f"body{i}")
    counts: dict[str, int] = {}
    for joint in spec.joints:
        if not joint.name:
            owner = joint.parent.name
            k = counts.get(owner, 0)
            counts[owner] = k + 1
            joint.name = fresh(f"{owner}_joint{k}")
    counts = {}
    for geom in spec.geoms:
        if not geom.name:
            owner = geom.parent.name
            k = counts.get(owner, 0)
            counts[owner] = k + 1
            geom.name = fresh(f"{owner}_geom{k}")


def _names(m: mujoco.MjModel, obj: mujoco.mjtObj, ids) -> list[str]:
    return [mujoco.mj_id2name(m, obj, int(i)) or f"#{int(i)}" for i in ids]


def _unsupported_tendons(m: mujoco.MjModel) -> list[int]:
    return [
        t
        for t in range(m.ntendon)
        if not is_fixed(m, t)
        or m.tendon_armature[t]
        or m.tendon_stiffnesspoly[t].any()
        or m.tendon_dampingpoly[t].any()
        or m.tendon_springyield[t]
    ]


def _unsupported_springs(m: mujoco.MjModel) -> list[int]:
    """Springs and dampers beyond linear hinge/slide springs: ball/free springs, polynomials."""
    scalar = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
    out = {
        j
        for j in range(m.njnt)
        if (m.jnt_stiffness[j] and int(m.jnt_type[j]) not in scalar)
        or m.jnt_stiffnesspoly[j].any()
        or m.jnt_springyield[j]
    }
    out |= {int(m.dof_jntid[d]) for d in range(m.nv) if m.dof_dampingpoly[d].any()}
    return sorted(out)


def unsupported_parts(m: mujoco.MjModel) -> dict[str, list[str]]:
    """Elements of a compiled model outside the toolkit's robot model, by kind.

    Supported (so not listed): fixed tendons, joint/tendon/connect/weld equalities, actuators
    on hinge and slide joints and fixed tendons (fixed or affine gain and bias), linear joint
    springs of hinge and slide joints, and dry friction (read, not in the dynamics).
    """
    O = mujoco.mjtObj
    fixed = {t for t in range(m.ntendon) if is_fixed(m, t)}
    bad_act = set(unsupported_actuators(m, fixed))
    bad_act |= {
        a for a in range(m.nu)
        if int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_TENDON)
        and m.tendon_actfrclimited[int(m.actuator_trnid[a, 0])]
    }  # fmt: skip
    out: dict[str, list[str]] = {
        "tendon": _names(m, O.mjOBJ_TENDON, _unsupported_tendons(m)),
        "equality": _names(
            m, O.mjOBJ_EQUALITY, [e for e in range(m.neq) if int(m.eq_type[e]) not in EQ_KINDS]
        ),
        "flex": _names(m, O.mjOBJ_FLEX, range(m.nflex)),
        "actuator": _names(m, O.mjOBJ_ACTUATOR, sorted(bad_act)),
        "hfield": _names(
            m, O.mjOBJ_GEOM, [g for g in range(m.ngeom) if int(m.geom_type[g]) in (1, 8)]
        ),
        "stiffness": _names(m, O.mjOBJ_JOINT, _unsupported_springs(m)),
        "gravcomp": _names(m, O.mjOBJ_BODY, [b for b in range(m.nbody) if m.body_gravcomp[b]]),
        "mocap": _names(m, O.mjOBJ_BODY, [b for b in range(m.nbody) if m.body_mocapid[b] >= 0]),
        "fluid": [
            f"{k}={v}"
            for k, v in (
                ("density", m.opt.density),
                ("viscosity", m.opt.viscosity),
                ("wind", np.abs(m.opt.wind).max()),
            )
            if v
        ],  # fmt: skip
    }
    if m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SPRING:
        out["stiffness"] = []
    return {k: v for k, v in out.items() if v}


_WHAT = {
    "tendon": "spatial tendons (or fixed tendons with armature, polynomial or plastic springs)",
    "equality": "equality constraints other than joint, tendon, connect and weld",
    "flex": "flex (deformable) objects",
    "actuator": "actuators other than on hinge/slide joints and fixed tendons with fixed or "
    "affine gain and bias (site, body, crank transmissions, muscles, actuator damping)",
    "hfield": "height-field or SDF geoms",
    "stiffness": "joints with springs or dampers other than linear hinge/slide springs "
    "(ball/free joint springs, stiffnesspoly, dampingpoly, springyield)",
    "frictionloss": "joints with dry friction (frictionloss)",
    "gravcomp": "bodies with gravity compensation (gravcomp)",
    "fluid": "fluid forces (option)",
    "mocap": "mocap bodies (moved by mocap_pos at run time; held at their model pose)",
}


def refuse_unsupported(m: mujoco.MjModel, what: str, ignore: tuple[str, ...]) -> list[str]:
    """Raise ModelError naming the unsupported elements not in ``ignore``; warn for the others.

    Returns:
        One line per ignored kind, naming its elements (empty when nothing was ignored).

    Raises:
        ModelError: an unknown ``ignore`` key, or unsupported elements not ignored.
    """
    bad = [k for k in ignore if k not in IGNORABLE]
    if bad:
        raise ModelError(f"unknown ignore key(s) {bad}; known: {', '.join(IGNORABLE)}")
    parts = unsupported_parts(m)
    refused = {k: v for k, v in parts.items() if k not in ignore}
    if refused:
        lines = [
            f"{_WHAT[k]} {v} (ignore=('{k}',) to load without them)" for k, v in refused.items()
        ]
        raise ModelError(
            f"{what} contains what the toolkit's rigid-body model cannot represent:\n- "
            + "\n- ".join(lines)
        )
    ignored = [f"{_WHAT[k]} {v}" for k, v in parts.items()]
    if ignored:
        warnings.warn(
            f"{what}: the robot model ignores " + "; ".join(ignored) + " (MuJoCo keeps them)",
            stacklevel=3,
        )
    return ignored
