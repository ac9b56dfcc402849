"""Identify a keypoint belt model (length, stiffness, damping) by stretching the MuJoCo belt."""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from toolkit.errors import ProblemError, SimulationError

#: Duration of the first (settling) pull and of each later steady stage [s].
SETTLE_S, STAGE_S = 3.0, 1.0
#: Averaging window of a steady stage [s] and the observation window of the step response [s].
AVERAGE_S, RISE_S = 0.2, 0.3
#: Velocity decay per step while settling (damps the belt's oscillation, not its length).
SETTLE_DAMPING = 0.98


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


def belt_length(data: mujoco.MjData) -> float:
    """Length of the closed polygon through the belt's vertices [m] (the scene's only flex)."""
    v = data.flexvert_xpos
    return float(np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).sum())


class BeltPuller:
    """Pulls a scene's belt apart at vertex 0 and the opposite vertex along x, without gravity.

    Args:
        model: A compiled belt scene (copied; gravity is switched off in the copy).
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = copy.deepcopy(model)
        self.model.opt.gravity[:] = 0.0  # a pure stretch test
        self.data = mujoco.MjData(self.model)
        n = int(self.model.flex_vertnum[0])
        self.bodies = (self.model.body("belt_0").id, self.model.body(f"belt_{n // 2}").id)

    def pull(self, force: float, duration: float, damp: bool) -> list[float]:
        """Pull with ``force`` [N] at each end for ``duration`` [s]; belt length [m] per step.

        Raises:
            SimulationError: The belt diverged.
        """
        out = []
        b0, b1 = self.bodies
        for _ in range(int(duration / self.model.opt.timestep)):
            self.data.xfrc_applied[b0, 0] = force
            self.data.xfrc_applied[b1, 0] = -force
            if damp:
                self.data.qvel[:] *= SETTLE_DAMPING
            mujoco.mj_step(self.model, self.data)
            out.append(belt_length(self.data))
        if not np.isfinite(out[-1]):
            raise SimulationError("belt stretch test diverged")
        return out


def stretch_test(
    model: mujoco.MjModel,
    n_keypoints: int = 8,
    forces: tuple[float, ...] = (0.5, 1.0, 2.0, 3.0),
) -> KeypointBeltParams:
    """Pull the MuJoCo belt apart at two opposite vertices (no gravity) and fit the keypoint model.

    The belt folds into two parallel strands, each carrying half the pull. The steady total
    length against tension gives the rest length (intercept) and EA (slope); the rise of the
    length after a force step gives a first-order time constant tau. A keypoint segment of rest
    length L0 = L / K then has k = EA / L0 and damping c = k * tau.

    Args:
        model: The compiled belt scene (its belt's numbers come from here, nowhere else).
        n_keypoints: Number of keypoints K of the planner's belt.
        forces: Pull forces [N] of the steady stages.

    Returns:
        The identified parameters.

    Raises:
        ProblemError: Bad arguments.
        SimulationError: The test diverged.
    """
    n = int(model.flex_vertnum[0])
    if n_keypoints < 3 or n % n_keypoints:
        raise ProblemError(f"n_keypoints must be >= 3 and divide the {n} belt vertices")
    if len(forces) < 2 or min(forces) <= 0:
        raise ProblemError("need at least two positive pull forces")
    puller = BeltPuller(model)
    dt = model.opt.timestep
    puller.pull(forces[0], SETTLE_S, damp=True)
    tensions, lengths = [], []
    base, rise = 0.0, np.zeros(0)
    for i, f in enumerate(forces):
        if i == 1:
            base = belt_length(puller.data)
            rise = np.array(puller.pull(f, RISE_S, damp=False))
        puller.pull(f, STAGE_S, damp=True)
        tensions.append(f / 2.0)
        lengths.append(float(np.mean(puller.pull(f, AVERAGE_S, damp=True))))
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
    vert = model.flex_vertbodyid[model.flex_vertadr[0] : model.flex_vertadr[0] + n]
    return KeypointBeltParams(
        n_keypoints=n_keypoints,
        mass=math.fsum(model.body_mass[vert]) / n_keypoints,
        rest_length=float(seg),
        stiffness=float(k),
        damping=float(k * tau),
        axial_stiffness=float(ea),
        time_constant=float(tau),
        belt_length=float(length0),
        fit_rms_strain=rms,
    )
