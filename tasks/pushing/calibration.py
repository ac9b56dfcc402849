"""Calibrate the planner's limit-surface c and pusher friction mu from pushes run in MuJoCo."""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from tasks.pushing.model import PushingScene, SliderParams
from tasks.pushing.quasi_static import simulate_quasi_static
from tasks.pushing.sim import PusherCommand, PushingSim
from toolkit.errors import DataError
from toolkit.fileio import write_json

HEADING_SCALE = 0.05
"""Metres per radian when heading errors enter the least-squares residual [m/rad]."""


@dataclass(frozen=True)
class CalibrationPush:
    """A straight pusher stroke against the slider's left face.

    Attributes:
        offset: Contact offset along the face from its centre [m].
        angle: Stroke direction relative to the face normal [rad].
        speed: Pusher speed [m/s].
        duration: Stroke duration [s].
    """

    offset: float
    angle: float
    speed: float = 0.05
    duration: float = 2.5


def default_pushes() -> list[CalibrationPush]:
    """Strokes that excite rotation (offsets) and sliding at the pusher (angles past the cone)."""
    out = []
    for off in (-0.025, 0.0, 0.015, 0.03):
        for ang in (-45.0, 0.0, 30.0, 50.0):
            out.append(CalibrationPush(off, float(np.radians(ang))))
    return out


@dataclass
class PushData:
    """Recorded MuJoCo pushes, all of equal length.

    Attributes:
        pusher_xy: Pusher centre paths, (P, T, 2) [m].
        slider_pose: Slider poses, (P, T, 3) [m, m, rad].
    """

    pusher_xy: np.ndarray
    slider_pose: np.ndarray


def simulate_pushes(
    scene: PushingScene, pushes: list[CalibrationPush], record_period: float = 0.01
) -> PushData:
    """Run the strokes in MuJoCo and record the pusher path and the slider pose."""
    if not pushes:
        raise DataError("no calibration pushes given")
    par = scene.params
    sim = PushingSim(scene)
    paths, poses = [], []
    for p in pushes:
        start = np.array([-par.half_x - par.pusher_radius - 0.002, p.offset])
        vel = p.speed * np.array([np.cos(p.angle), np.sin(p.angle)])
        sim.reset(np.zeros(3), start)

        def ctrl(st, start=start, vel=vel):
            return PusherCommand(start + vel * st.t, vel)

        ro = sim.rollout(ctrl, p.duration, control_period=0.01, record_period=record_period)
        paths.append(ro.pusher_xy)
        poses.append(ro.slider_pose)
    n = min(len(a) for a in paths)
    return PushData(np.array([a[:n] for a in paths]), np.array([a[:n] for a in poses]))


def model_residual(data: PushData, params: SliderParams, c: float, mu: float) -> np.ndarray:
    """Residual of the quasi-static model driven by the recorded pusher paths [m]."""
    qs, _ = simulate_quasi_static(
        data.pusher_xy, data.slider_pose[:, 0], params.half_x, params.half_y, c, mu,
        params.pusher_radius,
    )  # fmt: skip
    err = qs - data.slider_pose
    err[..., 2] *= HEADING_SCALE
    return err.ravel()


@dataclass
class Calibration:
    """Result of a calibration.

    Attributes:
        c: Fitted limit-surface ratio [m].
        mu_pusher: Fitted pusher friction [-].
        c_geometric: c from the support points of the scene [m].
        mu_scene: Pair friction set in the scene [-].
        rms_before_m: RMS residual with the scene's (c, mu) [m] (heading x HEADING_SCALE).
        rms_after_m: RMS residual with the fitted values [m].
        n_pushes: Number of strokes used.
    """

    c: float
    mu_pusher: float
    c_geometric: float
    mu_scene: float
    rms_before_m: float
    rms_after_m: float
    n_pushes: int

    def save(self, path: str | os.PathLike) -> Path:
        """Write the calibration as JSON, atomically."""
        return write_json(path, asdict(self))

    @classmethod
    def load(cls, path: str | os.PathLike) -> Calibration:
        """Read a calibration written by :meth:`save`."""
        try:
            raw = json.loads(Path(path).read_text())
            return cls(**{k: raw[k] for k in cls.__dataclass_fields__})
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise DataError(f"cannot read calibration {path}: {exc}") from exc


def calibrate(
    scene: PushingScene,
    pushes: list[CalibrationPush] | None = None,
    x0: tuple[float, float] | None = None,
    data: PushData | None = None,
) -> Calibration:
    """Fit c and mu so that the quasi-static model best reproduces MuJoCo's pushes.

    Least squares over log c and log mu (scipy) on the slider pose along every stroke, the
    model driven by the pusher path MuJoCo actually followed.

    Args:
        scene: The scene to calibrate against.
        pushes: Strokes (default :func:`default_pushes`).
        x0: Starting (c [m], mu [-]) (default: half and twice-ish off the scene's values).
        data: Pre-recorded pushes (skips the MuJoCo runs).

    Returns:
        The fitted values and the fit quality.
    """
    par = scene.params
    data = data if data is not None else simulate_pushes(scene, pushes or default_pushes())
    c0, mu0 = x0 if x0 is not None else (0.04, 0.5)

    def fun(z):
        return model_residual(data, par, float(np.exp(z[0])), float(np.exp(z[1])))

    sol = least_squares(
        fun, np.log([c0, mu0]), bounds=(np.log([0.003, 0.02]), np.log([0.2, 3.0])),
        diff_step=1e-3, x_scale=1.0,
    )  # fmt: skip
    c, mu = (float(v) for v in np.exp(sol.x))
    rms = lambda r: float(np.sqrt(np.mean(r**2)))  # noqa: E731
    return Calibration(
        c=c,
        mu_pusher=mu,
        c_geometric=par.c,
        mu_scene=par.mu_pusher,
        rms_before_m=rms(model_residual(data, par, par.c, par.mu_pusher)),
        rms_after_m=rms(sol.fun),
        n_pushes=int(data.pusher_xy.shape[0]),
    )
