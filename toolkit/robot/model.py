"""Robots from MJCF or URDF: Pinocchio model, collision geometry and cached casadi dynamics."""

from __future__ import annotations

import difflib
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import mujoco
import numpy as np
import pinocchio as pin

from toolkit.errors import FrameError, GeometryError, ModelError, ShapeError
from toolkit.robot import coordinates
from toolkit.robot.elements import Elements, RobotElements, read_elements
from toolkit.robot.from_mujoco import build_geometry, build_model
from toolkit.robot.mjcf import compile_spec, load_spec, refuse_unsupported
from toolkit.robot.mujoco_check import compare_with_mujoco
from toolkit.robot.rbd import RigidBodyTree
from toolkit.robot.validate import (
    check_element_numbers,
    check_mujoco_numbers,
    check_pinocchio_numbers,
)

Array = np.ndarray | ca.SX | ca.MX

#: Outputs (by function kind) that are matrices even when they have one column (one-dof robots).
_MATRIX_OUTPUTS = {
    "mass_matrix": (0,), "frame_jacobian": (0,), "frame_placement": (0,),
    "tendon_jacobian": (0,), "equality_jacobian": (0,),
}  # fmt: skip


def _is_symbolic(x: object) -> bool:
    return isinstance(x, ca.SX | ca.MX)


class Robot(RobotElements):
    """A kinematic tree with casadi kinematics and dynamics (see toolkit.robot.rbd for conventions).

    Every method takes numpy arrays (and returns numpy arrays) or casadi SX/MX column vectors
    (and returns casadi expressions). q follows Pinocchio's convention (quaternions x, y, z, w;
    continuous URDF joints as cos, sin); v and a have size nv. For robots from MJCF, q and v
    are MuJoCo's qpos and qvel except for free and ball joints (q_from_qpos, v_from_qvel).

    Attributes:
        model: the pin.Model (built from MuJoCo's compiled model, for MJCF).
        collision_model: pin.GeometryModel of the collision geometry, or None.
        visual_model: pin.GeometryModel of the visual geometry, or None.
        mj_model: MuJoCo's compiled model for MJCF robots, else None.
        spec: the MjSpec it was compiled from (MJCF robots), else None.
        ignored: parts of the MJCF left out of the robot model on request (ignore=...).
        elements: joint springs, dry friction, fixed tendons, actuators and equalities read
            from the MJCF (toolkit.robot.elements; see the tendons, actuators, equalities and
            frictionloss properties).
        source: where the model came from, for messages.
    """

    def __init__(
        self,
        model: pin.Model,
        collision_model: pin.GeometryModel | None = None,
        visual_model: pin.GeometryModel | None = None,
        mj_model: mujoco.MjModel | None = None,
        jit: bool = False,
    ) -> None:
        """Wrap a pin.Model (raises ModelError if it has unsupported joints).

        Args:
            model: the Pinocchio model.
            collision_model: its collision geometry.
            visual_model: its visual geometry.
            mj_model: MuJoCo's model of the same MJCF.
            jit: compile the casadi functions to C with the system compiler on first use.
        """
        self.model = model
        self.collision_model = collision_model
        self.visual_model = visual_model
        self.mj_model = mj_model
        self.spec: mujoco.MjSpec | None = None
        self.ignored: list[str] = []
        self.source = "a pin.Model"
        self.tree = RigidBodyTree(model)
        self.jit = jit
        self.elements = Elements()
        self._functions: dict[str, ca.Function] = {}

    # ------------------------------------------------------------------ loading

    @classmethod
    def from_mjcf(
        cls,
        source: str | os.PathLike | mujoco.MjSpec,
        *,
        base_dir: str | os.PathLike | None = None,
        geometry: bool = True,
        ignore: Sequence[str] = (),
        jit: bool = False,
    ) -> Robot:
        """Load an MJCF file, MJCF text or MjSpec through MuJoCo's compiler.

        MuJoCo resolves includes, defaults, frames, replicates, units and asset paths; the
        pin.Model is then built from the compiled MjModel (toolkit.robot.from_mujoco) and checked
        against it (body placements, inertias, joint parameters, mass matrix and bias forces at
        random states). q and v are MuJoCo's qpos and qvel for hinge and slide joints; free and
        ball joints convert with q_from_qpos / v_from_qvel (see toolkit.robot.coordinates).

        Args:
            source: path to an MJCF file, the MJCF text, or a mujoco.MjSpec (copied).
            base_dir: directory for relative asset and include paths of an MJCF string.
            geometry: also build the collision (meshes as convex hulls) and visual models.
            ignore: kinds of unsupported elements to leave out with a warning instead of
                refusing the file (toolkit.robot.mjcf.IGNORABLE: "tendon", "equality", "flex",
                "actuator", "hfield", "stiffness", "frictionloss", "gravcomp", "fluid", "mocap";
                "equality" / "actuator" drop all equalities / actuators, "frictionloss" zeroes
                the dry friction). Joint springs, fixed tendons, joint/tendon/connect/weld
                equalities, joint and tendon actuators and dry friction are read, not refused
                (docs/mjcf_elements.md).
            jit: see Robot.

        Raises:
            ModelError: the file is missing or malformed, MuJoCo rejects it, a number is bad,
                it contains elements the toolkit cannot represent (named), or the Pinocchio
                model disagrees with MuJoCo's (the body and the difference are named).
        """
        spec, what, _ = load_spec(source, base_dir)
        mj_model = compile_spec(spec, what)
        check_mujoco_numbers(mj_model, what)
        ignored = refuse_unsupported(mj_model, what, tuple(ignore))
        try:
            model, where = build_model(mj_model)
            collision = visual = None
            if geometry:
                skip = (1, 8) if "hfield" in ignore else ()
                collision = build_geometry(mj_model, where, True, skip)
                visual = build_geometry(mj_model, where, False, skip)
        except (ModelError, GeometryError) as exc:
            raise ModelError(f"{what}: {exc}") from exc
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"{what}: building the Pinocchio model failed: {exc}") from exc
        check_pinocchio_numbers(model, what)
        problems = compare_with_mujoco(model, mj_model)
        if problems:
            raise ModelError(
                f"the Pinocchio model of {what} disagrees with MuJoCo's:\n- "
                + "\n- ".join(problems)
            )
        robot = cls(model, collision, visual, mj_model, jit=jit)
        robot.spec, robot.ignored, robot.source = spec, ignored, what
        robot.elements = read_elements(mj_model, model, tuple(ignore))
        return robot

    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike,
        package_dirs: Sequence[str | os.PathLike] = (),
        floating_base: bool = False,
        lock_joints: Sequence[str] = (),
        geometry: bool = True,
        jit: bool = False,
    ) -> Robot:
        """Load a URDF with its collision and visual meshes.

        Args:
            path: the URDF file.
            package_dirs: directories that contain the packages of package:// mesh paths.
            floating_base: add a free-flyer root joint (q starts with x, y, z, qx, qy, qz, qw).
            lock_joints: joints fixed at their neutral value (e.g. gripper fingers or mimic
                joints, which this toolkit does not support).
            geometry: also build the geometry models (meshes must then exist).
            jit: see Robot.

        Raises:
            ModelError: the file or a mesh is missing, or a joint is unknown or unsupported.
        """
        path = Path(path)
        if not path.is_file():
            raise ModelError(f"URDF file not found: {path}")
        dirs = [str(Path(d)) for d in package_dirs]
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as exc:
            raise ModelError(f"URDF {path} is not valid XML: {exc}") from exc
        check_element_numbers(root, f"URDF {path}")  # urdfdom replaces NaN by a default
        if geometry:
            _check_meshes(path, dirs)
        try:
            if floating_base:
                model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
            else:
                model = pin.buildModelFromUrdf(str(path))
            collision = visual = None
            if geometry:
                collision = pin.buildGeomFromUrdf(
                    model, str(path), pin.COLLISION, package_dirs=dirs
                )
                visual = pin.buildGeomFromUrdf(model, str(path), pin.VISUAL, package_dirs=dirs)
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"Pinocchio cannot read {path}: {exc}") from exc
        check_pinocchio_numbers(model, f"URDF {path}")
        if lock_joints:
            missing = [n for n in lock_joints if not model.existJointName(n)]
            if missing:
                raise ModelError(f"cannot lock unknown joints {missing} of {path}")
            ids = [model.getJointId(n) for n in lock_joints]
            q0 = pin.neutral(model)
            try:
                if geometry:
                    model, (collision, visual) = pin.buildReducedModel(
                        model, [collision, visual], ids, q0
                    )
                else:
                    model = pin.buildReducedModel(model, ids, q0)
            except (RuntimeError, ValueError) as exc:
                raise ModelError(
                    f"Pinocchio cannot lock {list(lock_joints)} of {path}: {exc}"
                ) from exc
        robot = cls(model, collision, visual, None, jit=jit)
        robot.source = f"URDF {path}"
        return robot

    def __repr__(self) -> str:
        joints = [self.model.names[j] for j in range(1, self.model.njoints)]
        shown = ", ".join(joints[:8]) + (f", ... ({len(joints)} in all)" if len(joints) > 8 else "")
        bodies = sum(f.type == pin.FrameType.BODY for f in self.model.frames)
        geoms = len(self.collision_model.geometryObjects) if self.collision_model else 0
        mass = sum(self.model.inertias[j].mass for j in range(1, self.model.njoints))
        return (
            f"Robot('{self.model.name}' from {self.source}: nq={self.nq}, nv={self.nv}, "
            f"joints=[{shown}], {bodies} bodies, {geoms} collision geoms, "
            f"moving mass {mass:.4g} kg"
            + self.elements_summary()
            + (f", ignored: {'; '.join(self.ignored)}" if self.ignored else "")
            + ")"
        )

    # ------------------------------------------------------------------ MuJoCo coordinates

    def _mj(self) -> mujoco.MjModel:
        if self.mj_model is None or self.spec is None:
            raise ModelError(f"{self.source} has no MuJoCo model: load it with Robot.from_mjcf")
        return self.mj_model

    def q_from_qpos(self, qpos: np.ndarray) -> np.ndarray:
        """Robot configuration of a MuJoCo qpos (only quaternions are reordered)."""
        return coordinates.q_from_qpos(self._mj(), qpos)

    def qpos_from_q(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo qpos of a robot configuration."""
        return coordinates.qpos_from_q(self._mj(), q)

    def v_from_qvel(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Robot velocity of a MuJoCo qvel at MuJoCo configuration qpos (free-joint frames)."""
        return coordinates.v_from_qvel(self._mj(), qpos, qvel)

    def qvel_from_v(self, qpos: np.ndarray, v: np.ndarray) -> np.ndarray:
        """MuJoCo qvel of a robot velocity at MuJoCo configuration qpos."""
        return coordinates.qvel_from_v(self._mj(), qpos, v)

    # ------------------------------------------------------------------ sizes and names

    @property
    def nq(self) -> int:
        """Configuration size."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Velocity size."""
        return self.model.nv

    @property
    def frame_names(self) -> list[str]:
        """Names of all Pinocchio frames (bodies, joints, sites, ...)."""
        return [f.name for f in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Index of a frame; raises FrameError naming it and the closest known names.

        When several frames share the name (an MJCF body and a site or geom of the same name),
        the body frame wins, then operational frames (sites), then joint frames.
        """
        matches = [i for i, f in enumerate(self.model.frames) if f.name == name]
        if not matches:
            close = difflib.get_close_matches(name, self.frame_names, n=5, cutoff=0.4)
            hint = f"; close names: {', '.join(close)}" if close else ""
            raise FrameError(f"unknown frame '{name}'{hint}")
        order = [pin.BODY, pin.OP_FRAME, pin.JOINT, pin.FIXED_JOINT]
        rank = {t: k for k, t in enumerate(order)}
        return min(matches, key=lambda i: rank.get(self.model.frames[i].type, len(order)))

    def neutral(self) -> np.ndarray:
        """Neutral configuration (zero angles, identity quaternions)."""
        return pin.neutral(self.model)

    def random_configuration(self) -> np.ndarray:
        """Random configuration within the joint limits (which must be finite)."""
        return pin.randomConfiguration(self.model)

    # ------------------------------------------------------------------ casadi functions

    def function(self, name: str) -> ca.Function:
        """The cached casadi Function behind a method, for Function.map and code generation.

        Names: "mass_matrix", "rnea", "forward_dynamics", "integrate", "difference",
        "frame_placement:<frame>" (outputs R, p), "frame_jacobian:<frame>", "passive_force",
        "tendon_length", "tendon_jacobian", "actuator_force" (q, v, ctrl),
        "equality_residual", "equality_jacobian".
        """
        if name not in self._functions:
            self._functions[name] = self._build(name)
        return self._functions[name]

    def _build(self, name: str) -> ca.Function:
        q = ca.SX.sym("q", self.nq)
        v = ca.SX.sym("v", self.nv)
        a = ca.SX.sym("a", self.nv)
        kind, _, frame = name.partition(":")
        t = self.tree
        if kind == "mass_matrix":
            args, outs = [q], [t.crba(q)]
        elif kind == "rnea":
            args, outs = [q, v, a], [t.rnea(q, v, a) - self._passive_extra(q, v)]
        elif kind == "forward_dynamics":
            args, outs = [q, v, a], [t.aba(q, v, a + self._passive_extra(q, v))]
        elif kind == "integrate":
            args, outs = [q, v], [t.integrate(q, v)]
        elif kind == "difference":
            q1 = ca.SX.sym("q1", self.nq)
            args, outs = [q, q1], [t.difference(q, q1)]
        elif kind == "frame_placement":
            args, outs = [q], list(t.frame_placement(self.frame_id(frame), q))
        elif kind == "frame_jacobian":
            args, outs = [q], [t.frame_jacobian(self.frame_id(frame), q)]
        elif (built := self._element_function(kind, q, v)) is not None:
            args, outs = built
        else:
            raise ModelError(f"unknown robot function '{name}'")
        opts: dict = {"cse": True}
        if self.jit:
            opts.update({"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O2"]}})
        fname = f"{kind}_f{self.frame_id(frame)}" if frame else kind
        return ca.Function(fname, args, outs, opts)

    def _call(self, name: str, args: Sequence[tuple[Array, int, str]]) -> list:
        fn = self.function(name)  # unknown frames raise FrameError here, before shape checks
        prepared, symbolic = [], False
        for x, n, what in args:
            if _is_symbolic(x):
                if x.numel() != n:
                    raise ShapeError(f"{what} has {x.numel()} elements, expected {n}")
                prepared.append(ca.reshape(x, n, 1))
                symbolic = True
            else:
                arr = np.asarray(x, dtype=float).reshape(-1)
                if arr.size != n:
                    raise ShapeError(f"{what} has {arr.size} elements, expected {n}")
                prepared.append(arr)
        out = fn(*prepared)
        out = list(out) if isinstance(out, tuple | list) else [out]
        if symbolic:
            return out
        matrices = _MATRIX_OUTPUTS.get(name.partition(":")[0], ())
        res = []
        for k, o in enumerate(out):
            arr = np.array(o)
            res.append(arr.reshape(-1) if arr.shape[1] == 1 and k not in matrices else arr)
        return res

    def frame_placement(self, name: str, q: Array) -> Array:
        """Homogeneous 4 x 4 world placement of a frame (position in [m])."""
        R, p = self._call(f"frame_placement:{name}", [(q, self.nq, "q")])
        if _is_symbolic(R):
            return ca.vertcat(ca.horzcat(R, p), ca.horzcat(0, 0, 0, 1))
        return np.block([[R, p[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]])

    def frame_position(self, name: str, q: Array) -> Array:
        """World position [m] of a frame's origin."""
        return self._call(f"frame_placement:{name}", [(q, self.nq, "q")])[1]

    def frame_pose(self, name: str, q: Array) -> tuple[Array, Array]:
        """World position [m] and rotation matrix of a frame, from one evaluation."""
        R, p = self._call(f"frame_placement:{name}", [(q, self.nq, "q")])
        return p, R

    def frame_rotation(self, name: str, q: Array) -> Array:
        """World rotation matrix of a frame."""
        return self._call(f"frame_placement:{name}", [(q, self.nq, "q")])[0]

    def frame_jacobian(self, name: str, q: Array) -> Array:
        """World-aligned 6 x nv Jacobian of a frame's origin (linear rows [m/s], then angular).

        Equal to pin.getFrameJacobian(..., pin.LOCAL_WORLD_ALIGNED).
        """
        return self._call(f"frame_jacobian:{name}", [(q, self.nq, "q")])[0]

    def mass_matrix(self, q: Array) -> Array:
        """Joint-space mass matrix M(q) [kg] / [kg m^2], armature included."""
        return self._call("mass_matrix", [(q, self.nq, "q")])[0]

    def rnea(self, q: Array, v: Array, a: Array) -> Array:
        """Inverse dynamics tau = M a + C v + g + armature * a - passive_force(q, v) [N m] / [N].

        The passive force is joint damping (-damping * v) plus, for MJCF robots, joint and
        tendon springs and tendon dampers: tau is MuJoCo's qfrc_inverse without constraints.
        Dry friction and equality constraints are not in it (they are constraints).
        """
        return self._call("rnea", [(q, self.nq, "q"), (v, self.nv, "v"), (a, self.nv, "a")])[0]

    def forward_dynamics(self, q: Array, v: Array, tau: Array) -> Array:
        """Joint accelerations solving rnea(q, v, a) = tau (articulated-body algorithm)."""
        args = [(q, self.nq, "q"), (v, self.nv, "v"), (tau, self.nv, "tau")]
        return self._call("forward_dynamics", args)[0]

    def integrate(self, q: Array, v: Array) -> Array:
        """Configuration q (+) v reached by following velocity v for one second."""
        return self._call("integrate", [(q, self.nq, "q"), (v, self.nv, "v")])[0]

    def difference(self, q0: Array, q1: Array) -> Array:
        """Velocity v with q0 (+) v = q1 (pin.difference)."""
        return self._call("difference", [(q0, self.nq, "q0"), (q1, self.nq, "q1")])[0]


def _check_meshes(path: Path, package_dirs: list[str]) -> None:
    """Raise ModelError naming the first mesh of a URDF that cannot be found."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"URDF {path} is not valid XML: {exc}") from exc
    for mesh in root.iter("mesh"):
        fname = mesh.get("filename", "")
        if fname.startswith("package://"):
            rel = fname[len("package://") :]
            candidates = [Path(d) / rel for d in package_dirs]
            candidates += [path.parent / rel]
        elif fname.startswith("file://"):
            candidates = [Path(fname[len("file://") :])]
        else:
            candidates = [path.parent / fname]
        if not any(c.is_file() for c in candidates):
            where = f" (searched {', '.join(map(str, candidates))})"
            raise ModelError(f"mesh '{fname}' of URDF {path} not found{where}")
