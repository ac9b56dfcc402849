"""Soft-wall cart-pole as data source: parameters, an exact implicit-Euler simulator, inputs."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from tasks.cartpole.dynamics import (
    CartPoleParams,
    SoftWalls,
    mass_matrix_rhs,
    tip_x,
    wall_forces,
    wall_terms,
)
from tasks.cartpole.model import read_model
from tasks.models import path as model_path
from toolkit.errors import DataError, ProblemError

#: Names of the parameters an experiment may estimate, in a fixed order.
ESTIMATED = ("mc", "mp", "k")
#: The MJCF whose numbers are the known constants (lengths, walls, gravity) of the estimation.
KNOWN_MODEL = "walls_lcs.xml"


@dataclass(frozen=True)
class WallCartPoleParams:
    """Physical constants of the cart-pole whose pole tip meets two soft walls.

    Angle convention: ``theta = 0`` hangs down, the tip is at horizontal position
    ``x + l sin(theta)``; walls at ``+-d`` push on the tip with force
    ``lambda = k * max(0, penetration)`` (``0 <= lambda  ⊥  gap + lambda / k >= 0``).
    :func:`known_params` reads them from ``models/cartpole/walls_lcs.xml`` (the published LCS
    constants); estimation runs replace mc, mp and k.

    Attributes:
        mc: Cart mass [kg].
        mp: Pole mass [kg].
        l: Pivot-to-tip length [m] (where the walls act).
        lc: Pivot-to-centre-of-mass distance [m].
        inertia: Pole moment of inertia about its centre of mass [kg m^2].
        d: Distance of each wall from the origin [m].
        k: Wall stiffness [N/m].
        g: Gravity [m/s^2].
    """

    mc: float
    mp: float
    l: float  # noqa: E741
    lc: float
    inertia: float
    d: float
    k: float
    g: float

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            low = value < 0.0 if f.name == "inertia" else value <= 0.0
            if not np.isfinite(value) or low:
                raise ProblemError(f"cart-pole parameter {f.name} must be finite > 0, got {value}")
        if self.lc > self.l:
            raise ProblemError(f"centre of mass lc={self.lc} m lies beyond the tip l={self.l} m")

    @property
    def com(self) -> float:
        """Pivot to centre of mass [m] (the name :mod:`tasks.cartpole.dynamics` reads)."""
        return self.lc

    @property
    def I(self) -> float:  # noqa: E743
        """Pole inertia [kg m^2] (the name :mod:`tasks.cartpole.dynamics` reads)."""
        return self.inertia

    def replace(self, **changes: float) -> WallCartPoleParams:
        """Return a copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def task(self, u_max: float = 20.0, x_max: float = 2.0) -> tuple[CartPoleParams, SoftWalls]:
        """The same constants as the planner's ``tasks.cartpole.dynamics`` types."""
        par = CartPoleParams(self.mc, self.mp, self.l, self.lc, self.inertia, u_max, x_max, self.g)
        return par, SoftWalls(self.d, self.k)

    def estimated(self) -> dict[str, float]:
        """Return the estimated parameters by name (see ``ESTIMATED``)."""
        return {name: float(getattr(self, name)) for name in ESTIMATED}


@lru_cache(maxsize=1)
def _known() -> WallCartPoleParams:
    md = read_model(mujoco.MjModel.from_xml_path(str(model_path("cartpole", KNOWN_MODEL))))
    p, w = md.params, md.walls
    return WallCartPoleParams(p.mc, p.mp, p.l, p.com, p.I, w.d, w.k, p.g)


def known_params(**changes: float) -> WallCartPoleParams:
    """The constants of ``models/cartpole/walls_lcs.xml``, with some fields replaced."""
    return _known().replace(**changes) if changes else _known()


SCHEMES = ("implicit_euler", "midpoint")


def _scheme_points(scheme: str, q0, v0, q1, dt: float):
    """Velocity at the step end and the (configuration, velocity) where forces are evaluated."""
    if scheme == "implicit_euler":  # q1 = q0 + dt v1, forces at the end of the step
        v1 = (q1 - q0) / dt
        return v1, q1, v1
    if scheme == "midpoint":  # q1 = q0 + dt (v0 + v1) / 2, forces at the midpoint
        v1 = 2.0 * (q1 - q0) / dt - v0
        return v1, 0.5 * (q0 + q1), 0.5 * (v0 + v1)
    raise ProblemError(f"unknown scheme {scheme!r}; choose from {SCHEMES}")


def step_residual(
    params: WallCartPoleParams, q0, v0, q1, u: float, dt: float, scheme: str, lam=None
) -> np.ndarray:
    """Velocity rows of one step, ``M(z)(v1 - v0) - dt (B u + h(z, w) + J(z)^T lam)`` [N s].

    ``(z, w)`` is the end of the step (implicit Euler) or its midpoint; ``lam`` defaults to the
    exact wall forces at ``z``.
    """
    v1, z, w = _scheme_points(scheme, q0, v0, q1, dt)
    lam = wall_forces(z, params, params) if lam is None else lam
    M, rhs = mass_matrix_rhs(z, w, u, params)
    _, Q = wall_terms(z, lam, params, params)
    return M @ (v1 - v0) - dt * (rhs + Q)


def step(params: WallCartPoleParams, q0, v0, u: float, dt: float, scheme: str = "implicit_euler"):
    """One step of the planner's discretisation with the wall LCP solved exactly.

    Implicit Euler (the planner's scheme): ``q1 = q0 + dt v1``,
    ``M(q1)(v1 - v0) = dt (B u + h(q1, v1) + J(q1)^T lam)``, ``lam = k max(0, -gap(q1))``.
    The midpoint variant evaluates forces at ``((q0 + q1)/2, (v0 + v1)/2)`` with
    ``q1 = q0 + dt (v0 + v1)/2``. For each of the three contact modes (free, right wall, left
    wall) ``lam`` is linear in the penetration, the step is smooth and Newton's method solves it
    to 1e-13; the mode whose solution is consistent (active exactly when penetrating) is kept.

    Args:
        params: Physical constants.
        q0: Configuration ``(x [m], theta [rad])`` at the start of the step.
        v0: Velocity ``(xdot [m/s], thetadot [rad/s])`` at the start.
        u: Horizontal force on the cart during the step [N].
        dt: Step [s].
        scheme: "implicit_euler" or "midpoint".

    Returns:
        ``(q1, v1, lam)`` with ``lam = (lambda_right, lambda_left)`` [N] (at the force point).
    """
    q0 = np.asarray(q0, float)
    v0 = np.asarray(v0, float)
    for mode in (None, 0, 1):
        q1 = _newton(params, q0, v0, u, dt, scheme, mode)
        if q1 is None:
            continue
        v1, z, _ = _scheme_points(scheme, q0, v0, q1, dt)
        tip = tip_x(z, params)
        active = (tip - params.d > 0.0, -params.d - tip > 0.0)
        if (mode is None and not any(active)) or (mode is not None and active[mode]):
            return q1, v1, wall_forces(z, params, params)
    raise DataError(f"{scheme} step found no consistent contact mode (dt={dt} s)")


def _newton(params, q0, v0, u, dt, scheme, mode, tol: float = 1e-13, iters: int = 50):
    """Solve the smooth step equations of one contact mode for ``q1``; None if no convergence."""

    def res(q1):
        _, z, _ = _scheme_points(scheme, q0, v0, q1, dt)
        tip = tip_x(z, params)
        lam = np.zeros(2)
        if mode is not None:
            lam[mode] = params.k * ((tip - params.d) if mode == 0 else (-params.d - tip))
        return step_residual(params, q0, v0, q1, u, dt, scheme, lam)

    q1 = q0 + dt * v0
    h = 1e-7
    for _ in range(iters):
        r = res(q1)
        if np.max(np.abs(r)) < tol:
            return q1
        jac = np.empty((2, 2))
        for j in range(2):
            e = np.zeros(2)
            e[j] = h
            jac[:, j] = (res(q1 + e) - res(q1 - e)) / (2 * h)
        q1 = q1 + np.linalg.solve(jac, -r)
    return q1 if np.max(np.abs(res(q1))) < 1e-10 else None


def simulate_model(
    params: WallCartPoleParams, x0, u: np.ndarray, dt: float, scheme: str = "implicit_euler"
):
    """Roll the implicit-Euler model out under a piecewise-constant input.

    Args:
        params: Physical constants.
        x0: Initial state ``(x, theta, xdot, thetadot)`` [m, rad, m/s, rad/s].
        u: Input per interval (N,) [N]; ``u[k]`` acts on ``[t_k, t_k+1]``.
        dt: Step [s].
        scheme: "implicit_euler" (the planner's) or "midpoint".

    Returns:
        ``(states (N+1, 4), lam (N, 2))``; ``lam[k]`` is the wall force of interval k.
    """
    u = np.asarray(u, float).reshape(-1)
    x0 = np.asarray(x0, float).reshape(-1)
    if x0.shape != (4,) or not np.all(np.isfinite(x0)) or not np.all(np.isfinite(u)):
        raise DataError("x0 must be 4 finite numbers and u finite")
    states = np.empty((len(u) + 1, 4))
    lam = np.empty((len(u), 2))
    states[0] = x0
    for k, uk in enumerate(u):
        q1, v1, lam[k] = step(params, states[k, :2], states[k, 2:], float(uk), dt, scheme)
        states[k + 1] = np.concatenate([q1, v1])
    return states, lam


@dataclass(frozen=True)
class ExcitationDesign:
    """Input design: a PD force pulls the cart after a random multisine reference.

    The force is computed from the true state at each interval start and held (zero-order
    hold), so the recorded input is exactly what was applied.

    Attributes:
        amplitude: Reference amplitude [m] (the walls are hit for ~0.25 and above).
        freq_range: Frequencies of the sinusoids [Hz].
        n_sines: Number of sinusoids.
        kp: Position gain [N/m].
        kd: Velocity gain [N s/m].
        u_max: Input saturation [N].
    """

    amplitude: float = 0.32
    freq_range: tuple[float, float] = (0.3, 1.5)
    n_sines: int = 3
    kp: float = 40.0
    kd: float = 8.0
    u_max: float = 20.0

    def reference(self, rng: np.random.Generator):
        """Draw a reference ``r(t)`` [m] (a callable of time [s])."""
        f = rng.uniform(*self.freq_range, self.n_sines)
        a = rng.uniform(0.5, 1.0, self.n_sines)
        a = self.amplitude * a / a.sum()
        ph = rng.uniform(0, 2 * np.pi, self.n_sines)
        return lambda t: np.sum(a * np.sin(2 * np.pi * f * t + ph)) - np.sum(a * np.sin(ph))

    def force(self, ref, t: float, state: np.ndarray) -> float:
        """PD force [N] at time ``t`` [s] for the state ``(x, theta, xdot, thetadot)``."""
        u = self.kp * (ref(t) - state[0]) - self.kd * state[2]
        return float(np.clip(u, -self.u_max, self.u_max))


def excite_model(
    params: WallCartPoleParams,
    design: ExcitationDesign,
    rng,
    n: int,
    dt: float,
    scheme: str = "implicit_euler",
):
    """Simulate the model under the excitation; returns ``(states (n+1, 4), u (n,), lam)``."""
    ref = design.reference(rng)
    states = np.zeros((n + 1, 4))
    u = np.zeros(n)
    lam = np.zeros((n, 2))
    for k in range(n):
        u[k] = design.force(ref, k * dt, states[k])
        q1, v1, lam[k] = step(params, states[k, :2], states[k, 2:], u[k], dt, scheme)
        states[k + 1] = np.concatenate([q1, v1])
    return states, u, lam
