"""Measurement model: a pose seen with seeded Gaussian noise, a latency and a frame period."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from toolkit.errors import ProblemError

_EPS = 1e-9
"""Tolerance [s] on times (sampling on a fixed tick accumulates rounding)."""


@dataclass(frozen=True)
class Measurement:
    """One measured pose.

    Attributes:
        t: Time the measured pose belongs to (when the frame was taken) [s].
        t_arrival: Time the measurement reaches the controller, ``t + latency`` [s].
        value: The noisy pose (same units as the true one).
        truth: The true pose at ``t`` (for evaluation only: a controller must not read it).
    """

    t: float
    t_arrival: float
    value: np.ndarray
    truth: np.ndarray


class PoseMeasurement:
    """A sensor that sees a pose with Gaussian noise, ``latency`` seconds late.

    Feed it the true pose at every simulation tick with :meth:`observe`; :meth:`receive`
    returns the measurements that have arrived by a given time. A frame is taken every
    ``period`` (on the observed ticks), noise is drawn once per frame from a generator seeded
    with ``seed`` (the same seed gives the same noise sequence), and it arrives ``latency``
    later. Nothing in it knows what the pose describes: any vector with per-entry noise works.

    Args:
        sigma: Standard deviation of the noise per pose entry, e.g. (σ_x, σ_y, σ_θ)
            [m, m, rad]; zeros give exact measurements.
        latency: Delay from taking a frame to its arrival [s] (>= 0).
        period: Time between frames [s] (> 0); None takes a frame at every observed tick.
        seed: Seed of the noise generator.
        angles: Indices of entries that are angles (their noise is added, no wrapping).

    Raises:
        ProblemError: On negative or non-finite sigma, latency or period.
    """

    def __init__(
        self,
        sigma,
        latency: float = 0.0,
        period: float | None = None,
        seed: int | None = 0,
        angles: tuple[int, ...] = (),
    ) -> None:
        self.sigma = np.asarray(sigma, dtype=float).reshape(-1)
        if not np.all(np.isfinite(self.sigma)) or np.any(self.sigma < 0):
            raise ProblemError(f"measurement noise sigma must be finite and >= 0, got {sigma}")
        if not (np.isfinite(latency) and latency >= 0):
            raise ProblemError(f"measurement latency must be finite and >= 0 s, got {latency}")
        if period is not None and not (np.isfinite(period) and period > 0):
            raise ProblemError(f"measurement period must be > 0 s, got {period}")
        self.latency = float(latency)
        self.period = None if period is None else float(period)
        self.angles = tuple(angles)
        self.rng = np.random.default_rng(seed)
        self._in_flight: deque[Measurement] = deque()
        self._next_frame: float | None = None
        self.frames: list[Measurement] = []

    def observe(self, t: float, truth) -> None:
        """Give the true pose at time t [s]; takes a frame if one is due (ticks in order)."""
        truth = np.asarray(truth, dtype=float).reshape(-1)
        if truth.size != self.sigma.size:
            raise ProblemError(f"pose has {truth.size} entries, sigma {self.sigma.size}")
        if self._next_frame is not None and t < self._next_frame - _EPS:
            return
        noise = self.rng.standard_normal(truth.size) * self.sigma
        m = Measurement(float(t), float(t) + self.latency, truth + noise, truth.copy())
        self._in_flight.append(m)
        self.frames.append(m)
        base = float(t) if self._next_frame is None else self._next_frame
        self._next_frame = base + (self.period or 0.0)

    def receive(self, t: float) -> list[Measurement]:
        """The measurements that have arrived by time t [s] and were not received yet."""
        out = []
        while self._in_flight and self._in_flight[0].t_arrival <= t + _EPS:
            out.append(self._in_flight.popleft())
        return out
