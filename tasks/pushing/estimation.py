"""Slider pose estimation for the closed loop: a camera model and a quasi-static Kalman filter.

The controller never reads MuJoCo's slider pose: :class:`SliderEstimator` hands the true pose
to the sensor (:class:`toolkit.control.measurement.PoseMeasurement`: Gaussian noise, latency)
and fuses what arrives in an extended Kalman filter (:class:`toolkit.control.filter.
KalmanFilter`) whose process model is the planner's quasi-static pusher-slider moved by the
pusher's measured motion between control ticks (the robot's own joint positions). Late frames
are fused at their own time and the steps since are predicted again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tasks.pushing.model import SliderParams
from tasks.pushing.quasi_static import simulate_quasi_static
from toolkit.control.filter import KalmanFilter, wrap
from toolkit.control.measurement import PoseMeasurement
from toolkit.errors import ProblemError

ESTIMATORS = ("auto", "ekf", "none")
"""How the controller turns measurements into the pose it plans from (see :class:`Sensing`)."""


@dataclass(frozen=True)
class FilterTuning:
    """Noise levels of the pushing filter's process model.

    Attributes:
        per_metre: Variance growth of (x, y, θ) per metre of pusher travel
            [m²/m, m²/m, rad²/m]: the quasi-static model predicts MuJoCo to 0.6–4.5 mm /
            0.6–2° along a 0.3 m push (docs/model_and_physics.md#pushing-in-mujoco), plus mismatch.
        per_tick: Variance added at every step [m², m², rad²] (the slider at rest hardly moves).
        prior_sigma: Standard deviation of the start pose [m, m, rad].
    """

    per_metre: tuple[float, float, float] = (3e-4, 3e-4, 3e-2)
    per_tick: tuple[float, float, float] = (1e-10, 1e-10, 1e-8)
    prior_sigma: tuple[float, float, float] = (0.002, 0.002, 0.0175)


@dataclass(frozen=True)
class Sensing:
    """How the closed loop sees the slider: a camera model and what it makes of the frames.

    Attributes:
        pose_noise: standard deviations of the measured slider position (each axis) and
            heading [m, rad].
        latency: age of a measurement when it reaches the controller [s].
        frame_period: time between camera frames [s] (None: one per control tick).
        seed: seed of the measurement noise (None: not reproducible).
        estimator: "auto" (a Kalman filter when there is noise or latency, else the exact
            pose), "ekf" or "none" (the latest measurement as it is).
        filter_tuning: process noise of the filter.
    """

    pose_noise: tuple[float, float] = (0.0, 0.0)
    latency: float = 0.0
    frame_period: float | None = None
    seed: int | None = 0
    estimator: str = "auto"
    filter_tuning: FilterTuning = field(default_factory=FilterTuning)

    def __post_init__(self) -> None:
        noise = tuple(float(v) for v in self.pose_noise)
        if len(noise) != 2 or not all(math.isfinite(v) and v >= 0 for v in noise):
            raise ProblemError(
                f"pose_noise must be two finite sigmas >= 0 [m, rad], got {self.pose_noise}"
            )
        object.__setattr__(self, "pose_noise", noise)
        if not (math.isfinite(self.latency) and self.latency >= 0):
            raise ProblemError(f"latency must be a finite delay >= 0 [s], got {self.latency}")
        fp = self.frame_period
        if fp is not None and not (math.isfinite(fp) and fp > 0):
            raise ProblemError(f"frame_period must be a finite period > 0 [s] or None, got {fp}")
        if self.seed is not None and not (isinstance(self.seed, int) and self.seed >= 0):
            raise ProblemError(f"seed must be an integer >= 0 or None, got {self.seed!r}")
        if self.estimator not in ESTIMATORS:
            raise ProblemError(f"estimator must be one of {ESTIMATORS}, got {self.estimator!r}")
        if not isinstance(self.filter_tuning, FilterTuning):
            raise ProblemError("filter_tuning must be a FilterTuning")

    def report(self) -> dict:
        """``pose_noise`` [m, rad], ``latency_s`` and ``seed`` (JSON-ready)."""
        return {"pose_noise": list(self.pose_noise), "latency_s": float(self.latency),
                "seed": self.seed}  # fmt: skip


def pushing_process(params: SliderParams, c: float | None = None, mu: float | None = None):
    """Process model ``f(pose, (pusher_a, pusher_b)) -> pose`` and its batched Jacobian.

    Args:
        params: The planner's slider parameters.
        c: Limit-surface ratio [m] (default ``params.c``).
        mu: Pusher friction [-] (default ``params.mu_pusher``).
    """
    c = params.c if c is None else float(c)
    mu = params.mu_pusher if mu is None else float(mu)
    geom = (params.half_x, params.half_y, c, mu, params.pusher_radius)

    cache: dict = {}

    def both(pose, u, step: float = 1e-6):
        key = (np.asarray(pose, float).tobytes(), np.asarray(u, float).tobytes())
        if cache.get("key") != key:  # one batched call gives the step and its Jacobian
            poses = np.repeat(np.asarray(pose, float)[None], 4, axis=0)
            poses[1:] += step * np.eye(3)
            path = np.repeat(np.stack([u[0], u[1]])[None], 4, axis=0)
            out = simulate_quasi_static(path, poses, *geom)[0][:, -1]
            cache.update(key=key, x=out[0], F=(out[1:] - out[0]).T / step)
        return cache["x"].copy(), cache["F"].copy()

    return (lambda pose, u: both(pose, u)[0]), (lambda pose, u: both(pose, u)[1])


class SliderEstimator:
    """What the controller knows of the slider pose: measurements, filtered or raw.

    Args:
        params: The planner's slider parameters (the filter's process model).
        start: The nominal start pose (the filter's prior) [m, m, rad].
        sensing: The camera model and the estimator (None: ``Sensing()``, exact poses).
    """

    def __init__(self, params: SliderParams, start, sensing: Sensing | None = None) -> None:
        sensing = Sensing() if sensing is None else sensing
        s_pos, s_th = sensing.pose_noise
        latency = sensing.latency
        self.sensor = PoseMeasurement((s_pos, s_pos, s_th), latency, sensing.frame_period,
                                      sensing.seed, angles=(2,))  # fmt: skip
        clean = s_pos == 0 and s_th == 0 and latency == 0
        mode = sensing.estimator
        self.mode = ("none" if clean else "ekf") if mode == "auto" else mode
        self.tuning = sensing.filter_tuning
        self.filter: KalmanFilter | None = None
        self.pose = np.asarray(start, float).copy()
        self._pusher: np.ndarray | None = None
        self.log: list[tuple] = []  # (t, estimate, covariance diagonal, truth, last measurement)
        self._last_meas = self.pose.copy()
        if self.mode == "ekf":
            f, jac = pushing_process(params)
            per_m, per_tick = np.array(self.tuning.per_metre), np.array(self.tuning.per_tick)

            def q(_, u):
                return np.diag(per_tick + per_m * float(np.linalg.norm(u[1] - u[0])))

            R = np.maximum(np.array([s_pos, s_pos, s_th]) ** 2, 1e-12)
            P0 = np.array(self.tuning.prior_sigma) ** 2
            self.filter = KalmanFilter(self.pose, P0, f, q, R, angles=(2,), jacobian=jac,
                                       max_lag=max(1.0, 2 * latency + 0.1),
                                       replay="linear")  # fmt: skip

    def step(self, t: float, true_pose, pusher_xy) -> np.ndarray:
        """At a control tick: the sensor sees the true pose; returns the controller's pose.

        Args:
            t: Simulated time [s].
            true_pose: MuJoCo's slider pose (given to the sensor only, and to the log).
            pusher_xy: The pusher's measured position (the robot's own joints) [m].
        """
        pusher = np.asarray(pusher_xy, float).copy()
        if self.filter is not None and self._pusher is not None and t > self.filter.t + 1e-12:
            self.filter.predict(t, (self._pusher, pusher))
        self._pusher = pusher
        self.sensor.observe(t, true_pose)
        for m in self.sensor.receive(t):
            self._last_meas = m.value
            if self.filter is not None:
                self.filter.update(m.value, m.t)
        if self.filter is not None:
            self.pose = self.filter.x
            cov = np.diag(self.filter.P).copy()
        else:
            self.pose = self._last_meas.copy()
            cov = np.zeros(3)
        self.log.append((t, self.pose.copy(), cov, np.array(true_pose, float), self._last_meas))
        return self.pose.copy()

    def report(self) -> dict:
        """RMS errors against MuJoCo's true pose: the estimate and the raw measurements.

        Returns:
            estimator, estimate_rms_error_m, estimate_rms_heading_error_rad (estimate vs the
            true pose at the same tick), measurement_rms_error_m,
            measurement_rms_heading_error_rad (each frame vs the truth when it was taken:
            the sensor noise), stale_measurement_rms_error_m (the latest received frame vs
            the truth now: noise plus latency), frames, late_frames_rejected.
        """
        t, est, _, truth, last = (np.array(c) for c in zip(*self.log, strict=True))
        frames = self.sensor.frames
        fv = np.array([m.value for m in frames]) if frames else np.zeros((0, 3))
        ft = np.array([m.truth for m in frames]) if frames else np.zeros((0, 3))

        def rms(a, b):
            return float(np.sqrt(np.mean(np.sum((a[:, :2] - b[:, :2]) ** 2, axis=1))))

        def rms_th(a, b):
            return float(np.sqrt(np.mean(wrap(a[:, 2] - b[:, 2]) ** 2)))

        return {
            "estimator": self.mode,
            "estimate_rms_error_m": rms(est, truth),
            "estimate_rms_heading_error_rad": rms_th(est, truth),
            "measurement_rms_error_m": rms(fv, ft) if len(fv) else 0.0,
            "measurement_rms_heading_error_rad": rms_th(fv, ft) if len(fv) else 0.0,
            "stale_measurement_rms_error_m": rms(last, truth),
            "frames": len(frames),
            "late_frames_rejected": self.filter.rejected if self.filter is not None else 0,
        }

    def arrays(self) -> dict:
        """The log as arrays: t (K,), estimate (K, 3), covariance diagonal (K, 3), truth."""
        t, est, cov, truth, last = (np.array(c) for c in zip(*self.log, strict=True))
        return {"t": t, "estimate": est, "covariance": cov, "truth": truth, "measured": last}
