"""Extended Kalman filter with a user process model and late (out-of-sequence) measurements."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from toolkit.errors import DataError, ProblemError

Process = Callable[[np.ndarray, object], np.ndarray]
"""``process(x, u) -> x_next``: one step of the process model with input u."""

_EPS = 1e-9
"""Tolerance [s] when matching a measurement time to a stored step."""


def wrap(a):
    """Wrap angles to (-pi, pi] [rad]."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@dataclass
class _Step:
    """A stored filter step: the state after the input u was applied up to time t.

    F and Q are the step's Jacobian and process noise (None for the first step).
    """

    t: float
    x: np.ndarray
    P: np.ndarray
    u: object
    F: np.ndarray | None = None
    Q: np.ndarray | None = None


class KalmanFilter:
    """x_{k+1} = f(x_k, u_k) + w,  z = H x + v: an EKF that also takes late measurements.

    :meth:`predict` moves the estimate one step with the input actually applied (the
    Jacobian of f by forward differences unless ``jacobian`` is given); :meth:`update` fuses
    a measurement. A measurement of an earlier time (a sensor with latency) is fused at the
    stored step of its time and the later steps are predicted again with their stored inputs:
    with ``replay="exact"`` through the process model (the estimate is then what a filter
    that had received it on time would hold), with ``"linear"`` through the stored Jacobians
    (the correction carried forward to first order: no process evaluations).

    Args:
        x0: Initial estimate (n,).
        P0: Initial covariance (n, n) or its diagonal (n,).
        process: ``process(x, u) -> x_next``.
        process_noise: Covariance Q of w per step: (n, n), its diagonal (n,), or a callable
            ``Q(x, u) -> (n, n)`` (e.g. growing with the input's size).
        measurement_noise: Covariance R of v: (m, m) or its diagonal (m,).
        H: Measurement matrix (m, n) (default: the identity, the state is measured).
        angles: Indices of measurement entries that are angles (innovations wrapped).
        jacobian: ``jacobian(x, u) -> (n, n)`` of the process (default: finite differences).
        fd_step: Step of the finite differences.
        max_lag: How far back [s] late measurements are accepted (older ones are refused).
        t0: Time of the initial estimate [s].
        replay: How late measurements are carried to the present: "exact" or "linear".

    Raises:
        ProblemError: On inconsistent shapes or covariances that are not positive.
    """

    def __init__(
        self,
        x0,
        P0,
        process: Process,
        process_noise,
        measurement_noise,
        H=None,
        angles: tuple[int, ...] = (),
        jacobian: Callable[[np.ndarray, object], np.ndarray] | None = None,
        fd_step: float = 1e-6,
        max_lag: float = 1.0,
        t0: float = 0.0,
        replay: str = "exact",
    ) -> None:
        if replay not in ("exact", "linear"):
            raise ProblemError(f"replay must be 'exact' or 'linear', got {replay!r}")
        self.replay = replay
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        n = x0.size
        self.n = n
        self.H = np.eye(n) if H is None else np.atleast_2d(np.asarray(H, dtype=float))
        if self.H.shape[1] != n:
            raise ProblemError(f"H must have {n} columns, got shape {self.H.shape}")
        self.R = _covariance(measurement_noise, self.H.shape[0], "measurement_noise")
        self.process, self.jacobian = process, jacobian
        self._Q = process_noise if callable(process_noise) else _covariance(process_noise, n, "Q")
        self.angles, self.fd_step, self.max_lag = tuple(angles), float(fd_step), float(max_lag)
        self.steps = [_Step(float(t0), x0, _covariance(P0, n, "P0"), None)]
        self.rejected = 0

    # ----------------------------------------------------------------- state
    @property
    def t(self) -> float:
        """Time of the current estimate [s]."""
        return self.steps[-1].t

    @property
    def x(self) -> np.ndarray:
        """Current estimate (n,)."""
        return self.steps[-1].x.copy()

    @property
    def P(self) -> np.ndarray:
        """Current covariance (n, n)."""
        return self.steps[-1].P.copy()

    # ----------------------------------------------------------------- steps
    def _propagate(self, x: np.ndarray, P: np.ndarray, u):
        """One step: (x_next, P_next, F, Q)."""
        x1 = np.asarray(self.process(x, u), dtype=float).reshape(-1)
        if x1.shape != x.shape or not np.all(np.isfinite(x1)):
            raise DataError(f"process model returned {x1!r} for a state of size {x.size}")
        F = self.jacobian(x, u) if self.jacobian is not None else self._fd(x, u, x1)
        Q = _covariance(self._Q(x, u), self.n, "Q(x, u)") if callable(self._Q) else self._Q
        P1 = F @ P @ F.T + Q
        return x1, 0.5 * (P1 + P1.T), F, Q

    def _fd(self, x: np.ndarray, u, fx: np.ndarray) -> np.ndarray:
        F = np.empty((self.n, self.n))
        for j in range(self.n):
            xp = x.copy()
            xp[j] += self.fd_step
            F[:, j] = (np.asarray(self.process(xp, u), dtype=float).reshape(-1) - fx) / self.fd_step
        return F

    def predict(self, t: float, u) -> np.ndarray:
        """Move the estimate to time t [s] with the input u applied since :attr:`t`."""
        if t < self.t - _EPS:
            raise ProblemError(f"predict to t = {t} s before the estimate's t = {self.t} s")
        last = self.steps[-1]
        x1, P1, F, Q = self._propagate(last.x, last.P, u)
        self.steps.append(_Step(float(t), x1, P1, u, F, Q))
        while len(self.steps) > 2 and self.steps[1].t < t - self.max_lag - _EPS:
            self.steps.pop(0)
        return x1.copy()

    def _fuse(self, x: np.ndarray, P: np.ndarray, z: np.ndarray):
        innov = z - self.H @ x
        if self.angles:
            innov[list(self.angles)] = wrap(innov[list(self.angles)])
        S = self.H @ P @ self.H.T + self.R
        K = np.linalg.solve(S, self.H @ P).T
        x1 = x + K @ innov
        I_KH = np.eye(self.n) - K @ self.H
        P1 = I_KH @ P @ I_KH.T + K @ self.R @ K.T  # Joseph form: stays symmetric positive
        return x1, 0.5 * (P1 + P1.T)

    def update(self, z, t: float | None = None) -> np.ndarray:
        """Fuse a measurement z (m,) of time t [s] (None: of the current time).

        A measurement of an earlier stored step is fused there and the later steps are
        predicted again; one older than ``max_lag`` (or between steps) is refused and counted
        in :attr:`rejected`. Returns the current estimate.
        """
        z = np.asarray(z, dtype=float).reshape(-1)
        if z.size != self.H.shape[0] or not np.all(np.isfinite(z)):
            raise DataError(f"measurement must be {self.H.shape[0]} finite values, got {z}")
        i = len(self.steps) - 1
        if t is not None:
            times = np.array([s.t for s in self.steps])
            hit = np.flatnonzero(np.abs(times - t) <= _EPS)
            if hit.size == 0:
                self.rejected += 1
                return self.x
            i = int(hit[-1])
        st = self.steps[i]
        x, P = self._fuse(st.x, st.P, z)
        dx = x - st.x
        self.steps[i] = _Step(st.t, x, P, st.u, st.F, st.Q)
        for j in range(i + 1, len(self.steps)):
            sj = self.steps[j]
            if self.replay == "exact":
                x, P, F, Q = self._propagate(x, P, sj.u)
            else:
                F, Q = sj.F, sj.Q
                dx = F @ dx
                x = sj.x + dx
                P = F @ P @ F.T + Q
                P = 0.5 * (P + P.T)
            self.steps[j] = _Step(sj.t, x, P, sj.u, F, Q)
        return self.x


def _covariance(C, n: int, name: str) -> np.ndarray:
    C = np.asarray(C, dtype=float)
    if C.ndim <= 1:
        C = np.diag(np.broadcast_to(C, (n,)).astype(float))
    if C.shape != (n, n) or not np.all(np.isfinite(C)):
        raise ProblemError(f"{name} must be ({n},) or ({n}, {n}) and finite, got {C.shape}")
    if np.any(np.linalg.eigvalsh(0.5 * (C + C.T)) < -1e-12):
        raise ProblemError(f"{name} must be positive semi-definite")
    return C
