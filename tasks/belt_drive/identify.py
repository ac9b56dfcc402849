"""Identify a keypoint belt model (length, stiffness, damping) by stretching the MuJoCo belt."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from tasks.belt_drive.scene import BeltLayout, scene_xml
from toolkit.errors import ProblemError, SimulationError


@dataclass(frozen=True)
class KeypointBeltParams:
    """Keypoint belt model identified from MuJoCo.

    Attributes:
        n_keypoints: Number of keypoints around the closed belt.
        mass: Mass per keypoint [kg].
        rest_length: Rest length of one segment between neighbouring keypoints [m].
        stiffness: Stiffness of one segment [N/m] (one-sided: pulls only when stretched).
        damping: Damping of one segment [N s/m].
        axial_stiffness: Belt axial stiffness EA = tension / strain [N].
        time_constant: Time constant of the belt's step response [s].
        belt_length: Identified rest length of the whole belt [m].
        fit_rms_strain: RMS residual of the linear tension-strain fit.
    """

    n_keypoints: int
    mass: float
    rest_length: float
    stiffness: float
    damping: float
    axial_stiffness: float
    time_constant: float
    belt_length: float
    fit_rms_strain: float

    def to_dict(self) -> dict:
        """JSON-friendly dict."""
        return asdict(self)


def _length(data: mujoco.MjData) -> float:
    v = data.flexvert_xpos
    return float(np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).sum())


def stretch_test(
    layout: BeltLayout,
    n_keypoints: int = 8,
    forces: tuple[float, ...] = (0.5, 1.0, 2.0, 3.0),
) -> KeypointBeltParams:
    """Pull the MuJoCo belt apart at two opposite vertices (no gravity) and fit the keypoint model.

    The belt folds into two parallel strands, each carrying half the pull. The steady total
    length against tension gives the rest length (intercept) and EA (slope); the rise of the
    length after a force step gives a first-order time constant tau. A keypoint segment of rest
    length L0 = L / K then has k = EA / L0 and damping c = k * tau.

    Args:
        layout: Scene layout (the belt's numbers come from here, nowhere else).
        n_keypoints: Number of keypoints K of the planner's belt.
        forces: Pull forces [N] of the steady stages.

    Returns:
        The identified parameters.

    Raises:
        ProblemError: Bad arguments.
        SimulationError: The test diverged.
    """
    if n_keypoints < 3 or layout.n_vertices % n_keypoints:
        raise ProblemError(
            f"n_keypoints must be >= 3 and divide the {layout.n_vertices} belt vertices"
        )
    if len(forces) < 2 or min(forces) <= 0:
        raise ProblemError("need at least two positive pull forces")
    model = mujoco.MjModel.from_xml_string(scene_xml(layout, ()))
    model.opt.gravity[:] = 0.0  # a pure stretch test
    data = mujoco.MjData(model)
    n = layout.n_vertices
    b0, b1 = model.body("belt_0").id, model.body(f"belt_{n // 2}").id
    dt = model.opt.timestep

    def pull(force: float, duration: float, damp: bool) -> list[float]:
        out = []
        for _ in range(int(duration / dt)):
            data.xfrc_applied[b0, 0] = force
            data.xfrc_applied[b1, 0] = -force
            if damp:
                data.qvel[:] *= 0.98
            mujoco.mj_step(model, data)
            out.append(_length(data))
        if not np.isfinite(out[-1]):
            raise SimulationError("belt stretch test diverged")
        return out

    pull(forces[0], 3.0, damp=True)
    tensions, lengths = [], []
    rise = None
    for i, f in enumerate(forces):
        if i == 1:
            base = _length(data)
            rise = np.array(pull(f, 0.3, damp=False))
        pull(f, 1.0, damp=True)
        tensions.append(f / 2.0)
        lengths.append(float(np.mean(pull(f, 0.2, damp=True))))
    t, ell = np.array(tensions), np.array(lengths)
    slope, length0 = np.polyfit(t, ell, 1)
    strain = (ell - length0) / length0
    ea = 1.0 / (slope / length0)
    rms = float(np.sqrt(np.mean((strain - t / ea) ** 2)))
    target = base + 0.632 * (lengths[1] - base)
    idx = int(np.argmax(rise >= target)) if np.any(rise >= target) else len(rise) - 1
    tau = max((idx + 1) * dt, dt)
    seg = length0 / n_keypoints
    k = ea / seg
    return KeypointBeltParams(
        n_keypoints=n_keypoints,
        mass=layout.belt_mass / n_keypoints,
        rest_length=float(seg),
        stiffness=float(k),
        damping=float(k * tau),
        axial_stiffness=float(ea),
        time_constant=float(tau),
        belt_length=float(length0),
        fit_rms_strain=rms,
    )
