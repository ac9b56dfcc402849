"""A pin.Model and its geometry built from MuJoCo's compiled model (MuJoCo is the parser).

Every MuJoCo body becomes a Pinocchio BODY frame of the same name, every site an OP_FRAME, every
hinge/slide/ball/free joint a Pinocchio joint of the same name (several joints of one body: one
``JointModelComposite`` named by its joints joined with "+"). The construction reproduces
MuJoCo's kinematics (``mj_kinematics``): a body is placed at ``body_pos``/``body_quat`` in its
parent, then each of its joints in turn moves it, a hinge rotating it by ``qpos - ref`` about
the joint's anchor ``jnt_pos`` and axis ``jnt_axis`` (body frame), a slide translating it by
``(qpos - ref) * jnt_axis``, a ball rotating it by the quaternion ``qpos`` about the anchor; a
free joint sets the world pose of a top-level body. Hence, for hinge and slide joints,
Pinocchio's ``q`` and ``v`` are MuJoCo's ``qpos`` and ``qvel`` entry for entry (``ref`` is
absorbed in the joint placement); free and ball joints differ in quaternion order and in the
frame of the free joint's linear velocity (see ``toolkit.robot.coordinates``).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from toolkit.errors import ModelError

_HINGE, _SLIDE, _BALL, _FREE = (
    mujoco.mjtJoint.mjJNT_HINGE,
    mujoco.mjtJoint.mjJNT_SLIDE,
    mujoco.mjtJoint.mjJNT_BALL,
    mujoco.mjtJoint.mjJNT_FREE,
)
_G = mujoco.mjtGeom


def _quat_matrix(quat: np.ndarray) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
    return R.reshape(3, 3)


def _se3(pos: np.ndarray, quat: np.ndarray) -> pin.SE3:
    return pin.SE3(_quat_matrix(quat), np.array(pos, dtype=float))


def _translation(p: np.ndarray) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array(p, dtype=float))


def disabled(m: mujoco.MjModel, flag: str) -> bool:
    """Whether a MuJoCo disable flag (e.g. "GRAVITY", "DAMPER", "SPRING") is set."""
    return bool(m.opt.disableflags & getattr(mujoco.mjtDisableBit, f"mjDSBL_{flag}"))


def effective_gravity(m: mujoco.MjModel) -> np.ndarray:
    """Gravity [m/s^2] MuJoCo applies: opt.gravity, or zero with <flag gravity="disable"/>."""
    return np.zeros(3) if disabled(m, "GRAVITY") else np.array(m.opt.gravity, dtype=float)


def body_name(m: mujoco.MjModel, b: int) -> str:
    """Name of a MuJoCo body (``body<b>`` when unnamed)."""
    return m.body(b).name or f"body{b}"


def joint_name(m: mujoco.MjModel, j: int) -> str:
    """Name of a MuJoCo joint (``<body>_joint<j>`` when unnamed)."""
    return m.joint(j).name or f"{body_name(m, int(m.jnt_bodyid[j]))}_joint{j}"


def geom_name(m: mujoco.MjModel, g: int) -> str:
    """Name of a MuJoCo geom (``<body>_geom<g>`` when unnamed)."""
    return m.geom(g).name or f"{body_name(m, int(m.geom_bodyid[g]))}_geom{g}"


def _elementary(m: mujoco.MjModel, j: int) -> tuple[pin.JointModel, pin.SE3, pin.SE3]:
    """Pinocchio joint of one MuJoCo joint, its placement before the motion and after it.

    MuJoCo moves the body by ``T(jp) Motion(q - ref) T(-jp)``; Pinocchio by
    ``before * Motion(q) * after`` with ``before = T(jp) Motion(-ref)`` and ``after = T(-jp)``.
    """
    kind, jp = int(m.jnt_type[j]), np.array(m.jnt_pos[j], dtype=float)
    axis = np.array(m.jnt_axis[j], dtype=float)
    ref = float(m.qpos0[m.jnt_qposadr[j]])
    if kind == _HINGE:
        before = _translation(jp) * pin.SE3(pin.exp3(-ref * axis), np.zeros(3))
        return pin.JointModelRevoluteUnaligned(axis), before, _translation(-jp)
    if kind == _SLIDE:
        before = _translation(jp - ref * axis)
        return pin.JointModelPrismaticUnaligned(axis), before, _translation(-jp)
    if kind == _BALL:
        return pin.JointModelSpherical(), _translation(jp), _translation(-jp)
    raise ModelError(f"joint '{joint_name(m, j)}': a free joint must be the only joint of its body")


def _joint_of_body(m: mujoco.MjModel, b: int) -> tuple[pin.JointModel, pin.SE3, pin.SE3, str]:
    """(joint model, placement before, placement of the body after, name) of a body's joints."""
    ids = list(range(int(m.body_jntadr[b]), int(m.body_jntadr[b] + m.body_jntnum[b])))
    name = "+".join(joint_name(m, j) for j in ids)
    if any(int(m.jnt_type[j]) == _FREE for j in ids):
        if len(ids) > 1 or int(m.body_parentid[b]) != 0:
            raise ModelError(
                f"body '{body_name(m, b)}': a free joint is supported only as the single joint "
                "of a top-level body"
            )
        return pin.JointModelFreeFlyer(), pin.SE3.Identity(), pin.SE3.Identity(), name
    parts = [_elementary(m, j) for j in ids]
    if len(parts) == 1:
        jm, before, after = parts[0]
        return jm, before, after, name
    comp = pin.JointModelComposite()
    previous_after = pin.SE3.Identity()
    for k, (jm, before, after) in enumerate(parts):
        comp.addJoint(jm, previous_after * before if k else pin.SE3.Identity())
        previous_after = after
    return comp, parts[0][1], parts[-1][2], name


def _body_inertia(m: mujoco.MjModel, b: int) -> pin.Inertia:
    R = _quat_matrix(m.body_iquat[b])
    inertia = R @ np.diag(m.body_inertia[b]) @ R.T
    return pin.Inertia(float(m.body_mass[b]), np.array(m.body_ipos[b], dtype=float), inertia)


def build_model(m: mujoco.MjModel) -> tuple[pin.Model, dict[int, tuple[int, pin.SE3, int]]]:
    """The pin.Model of a compiled MuJoCo model.

    Returns:
        The model and, per MuJoCo body id, (Pinocchio joint id, placement of the body frame in
        that joint's frame, BODY frame id); body 0 is the world (universe joint, identity).
    """
    model = pin.Model()
    model.name = m.names[: m.names.index(b"\0")].decode() if m.names else "mujoco"
    where: dict[int, tuple[int, pin.SE3, int]] = {0: (0, pin.SE3.Identity(), 0)}
    for b in range(1, m.nbody):
        parent_joint, X_parent, parent_frame = where[int(m.body_parentid[b])]
        rel = X_parent * _se3(m.body_pos[b], m.body_quat[b])
        if m.body_jntnum[b] == 0:
            jid, X = parent_joint, rel
        else:
            jm, before, X, name = _joint_of_body(m, b)
            placement = before if jm.shortname() == "JointModelFreeFlyer" else rel * before
            jid = model.addJoint(parent_joint, jm, placement, name)
            parent_frame = model.addJointFrame(jid, parent_frame)
        model.appendBodyToJoint(jid, _body_inertia(m, b), X)
        fid = model.addBodyFrame(body_name(m, b), jid, X, parent_frame)
        where[b] = (jid, X, fid)
    _set_joint_parameters(model, m)
    for s in range(m.nsite):
        jid, X, fid = where[int(m.site_bodyid[s])]
        placement = X * _se3(m.site_pos[s], m.site_quat[s])
        name = m.site(s).name or f"site{s}"
        model.addFrame(pin.Frame(name, jid, fid, placement, pin.FrameType.OP_FRAME))
    model.gravity = pin.Motion(np.r_[effective_gravity(m), np.zeros(3)])
    return model, where


def _set_joint_parameters(model: pin.Model, m: mujoco.MjModel) -> None:
    """Limits, damping, armature and effort limits (from joint-driving actuators)."""
    model.lowerPositionLimit[:] = -np.inf
    model.upperPositionLimit[:] = np.inf
    effort = np.full(m.nv, np.inf)
    for a in range(m.nu):
        if int(m.actuator_trntype[a]) not in (0, 1):  # joint, jointinparent
            continue
        j, gear = int(m.actuator_trnid[a, 0]), abs(float(m.actuator_gear[a, 0]))
        bound = np.inf
        if m.actuator_ctrllimited[a]:
            bound = gear * np.abs(m.actuator_ctrlrange[a]).max()
        if m.actuator_forcelimited[a]:
            bound = min(bound, np.abs(m.actuator_forcerange[a]).max())
        if int(m.jnt_type[j]) in (_HINGE, _SLIDE):
            dof = int(m.jnt_dofadr[j])
            effort[dof] = bound if not np.isfinite(effort[dof]) else effort[dof] + bound
    for j in range(m.njnt):
        kind, adr, dof = int(m.jnt_type[j]), int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
        if kind in (_HINGE, _SLIDE) and m.jnt_limited[j]:
            model.lowerPositionLimit[adr], model.upperPositionLimit[adr] = m.jnt_range[j]
        if kind in (_HINGE, _SLIDE) and m.jnt_actfrclimited[j]:
            effort[dof] = min(effort[dof], np.abs(m.jnt_actfrcrange[j]).max())
        quat = {_BALL: slice(adr, adr + 4), _FREE: slice(adr + 3, adr + 7)}.get(kind)
        if quat is not None:
            model.lowerPositionLimit[quat], model.upperPositionLimit[quat] = -1.0, 1.0
    model.damping[:] = 0.0 if disabled(m, "DAMPER") else m.dof_damping
    model.armature[:] = m.dof_armature
    model.effortLimit[:] = effort


def _mesh_arrays(m: mujoco.MjModel, mesh: int) -> tuple[np.ndarray, np.ndarray]:
    va, vn = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
    fa, fn = int(m.mesh_faceadr[mesh]), int(m.mesh_facenum[mesh])
    return np.array(m.mesh_vert[va : va + vn], dtype=float), np.array(
        m.mesh_face[fa : fa + fn], dtype=int
    )


def geom_shape(m: mujoco.MjModel, g: int, hull: bool = True):
    """Coal geometry of a MuJoCo geom in the geom's frame.

    Meshes become their convex hull (what MuJoCo collides with) when ``hull``, else a BVH of
    their triangles (for display). Planes become half-spaces z <= 0.

    Raises:
        ModelError: a height field or SDF geom (no Coal counterpart here).
    """
    import coal

    kind, size = int(m.geom_type[g]), np.array(m.geom_size[g], dtype=float)
    if kind == _G.mjGEOM_SPHERE:
        return coal.Sphere(size[0])
    if kind == _G.mjGEOM_CAPSULE:
        return coal.Capsule(size[0], 2 * size[1])
    if kind == _G.mjGEOM_CYLINDER:
        return coal.Cylinder(size[0], 2 * size[1])
    if kind == _G.mjGEOM_BOX:
        return coal.Box(*(2 * size))
    if kind == _G.mjGEOM_ELLIPSOID:
        return coal.Ellipsoid(*size)
    if kind == _G.mjGEOM_PLANE:
        return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    if kind == _G.mjGEOM_MESH:
        verts, faces = _mesh_arrays(m, int(m.geom_dataid[g]))
        if hull:
            from toolkit.geometry.shapes import convex_hull

            return convex_hull(verts)
        pts, tris = coal.StdVec_Vec3s(), coal.StdVec_Triangle()
        for p in verts:
            pts.append(p)
        for a, b, c in faces:
            tris.append(coal.Triangle(int(a), int(b), int(c)))
        bvh = coal.BVHModelOBBRSS()
        bvh.beginModel(len(faces), len(verts))
        bvh.addSubModel(pts, tris)
        bvh.endModel()
        return bvh
    raise ModelError(
        f"geom '{geom_name(m, g)}' is a {mujoco.mjtGeom(kind).name[7:].lower()}, which has no "
        "Coal shape here; pass ignore=('hfield',) to leave it out of the collision model"
    )


def build_geometry(
    m: mujoco.MjModel,
    where: dict[int, tuple[int, pin.SE3, int]],
    collision: bool,
    skip_kinds: tuple[int, ...] = (),
) -> pin.GeometryModel:
    """Collision geoms (contype or conaffinity nonzero) or all geoms (visual) as a GeometryModel.

    Args:
        m: the compiled model.
        where: the body placements returned by build_model.
        collision: collision geoms only (meshes as convex hulls) or every geom (meshes as BVH).
        skip_kinds: MuJoCo geom types left out (height fields when ignored).
    """
    gmodel = pin.GeometryModel()
    for g in range(m.ngeom):
        if int(m.geom_type[g]) in skip_kinds:
            continue
        if collision and not (m.geom_contype[g] or m.geom_conaffinity[g]):
            continue
        jid, X, fid = where[int(m.geom_bodyid[g])]
        placement = X * _se3(m.geom_pos[g], m.geom_quat[g])
        obj = pin.GeometryObject(geom_name(m, g), jid, fid, placement, geom_shape(m, g, collision))
        obj.meshColor = np.array(m.geom_rgba[g], dtype=float)
        gmodel.addGeometryObject(obj)
    return gmodel
