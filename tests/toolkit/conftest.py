"""Small problems the toolkit tests share: a double integrator and a cart-pole, written inline."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from toolkit.problem import Problem

GRAVITY = 9.81  # [m/s²]


@dataclasses.dataclass(frozen=True)
class CartPole:
    """Cart-pole constants, θ = 0 hanging down; a point mass at the pole tip.

    Attributes:
        mc: Cart mass [kg].
        mp: Pole (tip) mass [kg].
        l: Pole length, pivot to tip [m].
        u_max: Bound on the horizontal force on the cart [N].
        x_max: Bound on the cart position [m].
    """

    mc: float = 1.0
    mp: float = 1.0
    l: float = 0.75  # noqa: E741
    u_max: float = 20.0
    x_max: float = 2.0


def mass_matrix_rhs(q, v, u, par: CartPole):
    """M(q) and rhs with M v̇ = rhs for q = (x, θ) (casadi or numpy inputs)."""
    c, s = ca.cos(q[1]), ca.sin(q[1])
    m = ca.vertcat(
        ca.horzcat(par.mc + par.mp, par.mp * par.l * c),
        ca.horzcat(par.mp * par.l * c, par.mp * par.l**2),
    )
    rhs = ca.vertcat(u + par.mp * par.l * s * v[1] ** 2, -par.mp * GRAVITY * par.l * s)
    return m, rhs


def f_numpy(x: np.ndarray, u: float, par: CartPole) -> np.ndarray:
    """ẋ of the cart-pole for x = (x, θ, ẋ, θ̇), numpy (the "real" system of the MPC tests)."""
    th, w = x[1], x[3]
    c, s = np.cos(th), np.sin(th)
    m = np.array([[par.mc + par.mp, par.mp * par.l * c], [par.mp * par.l * c, par.mp * par.l**2]])
    rhs = np.array([u + par.mp * par.l * s * w**2, -par.mp * GRAVITY * par.l * s])
    return np.concatenate([x[2:], np.linalg.solve(m, rhs)])


def _base(name: str, par: CartPole):
    prob = Problem(name)
    q = prob.state("q", 2, lb=[-par.x_max, -np.inf], ub=[par.x_max, np.inf], initial=[0.0, 0.0])
    v = prob.state("v", 2, initial=[0.0, 0.0])
    u = prob.control("u", 1, lb=-par.u_max, ub=par.u_max)
    return prob, q, v, u


def swing_up(
    N: int = 100,
    dt: float = 0.033,
    par: CartPole | None = None,
    scheme: str = "implicit_euler",
    horizon_constant: bool = False,
) -> Problem:
    """Swing up from (0, 0) to (0, π) at rest in N·dt seconds, minimising ∫u² dt.

    With ``horizon_constant`` the duration is the constant "H" (default N·dt).
    """
    par = par or CartPole()
    prob, q, v, u = _base("swing_up", par)
    m, rhs = mass_matrix_rhs(q, v, u, par)
    duration = prob.constant("H", 1, value=N * dt) if horizon_constant else N * dt
    ph = prob.phase("swing", N=N, duration=duration, scheme=scheme)
    ph.ode(q, v)
    ph.dae(m @ prob.der(v) - rhs)
    ph.running_cost(u**2)
    prob.final_state(q, [0.0, np.pi])
    prob.final_state(v, [0.0, 0.0])
    return prob


#: A light cart-pole between soft walls (REFERENCE.md's second LCS set).
LIGHT = CartPole(mc=1.0, mp=0.1, l=0.5, u_max=20.0, x_max=0.3)
WALL_D, WALL_K = 0.15, 10.0  # wall distance [m], stiffness [N/m]


def soft_walls(N: int = 100, dt: float = 0.033) -> Problem:
    """Swing-up between walls at ±0.15 m acting on the pole tip as one-sided springs.

    Per wall ``0 <= λ ⊥ s >= 0`` with ``s = gap + λ/k``: λ = k · penetration past the wall.
    """
    par = LIGHT
    prob, q, v, u = _base("soft_walls", par)
    lam = prob.algebraic("lam", 2, lb=0.0, ub=np.inf)  # right, left wall force [N]
    s = prob.algebraic("s", 2, lb=0.0, ub=np.inf)  # gap + λ/k [m]
    m, rhs = mass_matrix_rhs(q, v, u, par)
    tip = q[0] + par.l * ca.sin(q[1])
    gap = ca.vertcat(WALL_D - tip, tip + WALL_D)
    jac = ca.horzcat(1, par.l * ca.cos(q[1]))  # d tip / dq
    ph = prob.phase("swing", N=N, duration=N * dt)
    ph.ode(q, v)
    ph.dae(m @ prob.der(v) - rhs - jac.T * (lam[1] - lam[0]))
    ph.equation(s - gap - lam / WALL_K)
    ph.complementarity(("lam", "lower"), ("s", "lower"))
    ph.running_cost(u**2)
    prob.final_state(q, [0.0, np.pi])
    prob.final_state(v, [0.0, 0.0])
    return prob


def double_integrator(N: int = 40, duration: float = 2.0, scheme: str = "implicit_euler"):
    """Move a unit mass from 0 to 1 at rest in ``duration`` [s], minimising ∫u² dt, |u| <= 2."""
    prob = Problem("di")
    x = prob.state("x", 1, initial=0.0)
    v = prob.state("v", 1, initial=0.0)
    u = prob.control("u", 1, lb=-2, ub=2)
    ph = prob.phase("move", N=N, duration=duration, scheme=scheme)
    ph.ode(x, v)
    ph.ode(v, u)
    ph.running_cost(u**2)
    prob.final_state(x, 1.0)
    prob.final_state(v, 0.0)
    return prob


@pytest.fixture(scope="session")
def di():
    """Builder of the double-integrator problem (see :func:`double_integrator`)."""
    return double_integrator


@pytest.fixture(scope="session")
def cartpole() -> SimpleNamespace:
    """The inline cart-pole: params type, builders, casadi and numpy dynamics."""
    return SimpleNamespace(
        Params=CartPole,
        swing_up=swing_up,
        soft_walls=soft_walls,
        mass_matrix_rhs=mass_matrix_rhs,
        f=f_numpy,
    )


# ----------------------------------------------------------------------------- geometry


@pytest.fixture(scope="session")
def passage() -> SimpleNamespace:
    """A point or small box moving in the plane from A to B past a square, planned 3 cm clear.

    Gives the constants, ``guess_path()`` (an arc over the square), ``point_problem()`` ->
    (problem, phase, position symbol) without the obstacle, and ``check(plan, body)`` (reaches
    B, the audited clearance is non-negative and active).
    """
    from toolkit.geometry import Obstacle, audit_plan

    n_intervals, duration = 30, 1.0
    start, goal = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    center, side = np.array([0.5, 0.03]), 0.2
    square = center + side / 2 * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])
    obstacle = Obstacle.planar_box("square", center, [side, side])
    margin = 0.03  # planned clearance [m]

    def guess_path():
        s = np.linspace(0.0, 1.0, n_intervals + 1)
        return np.c_[s, 0.25 * np.sin(np.pi * s)]

    def point_problem():
        prob = Problem("pass_square")
        pos = prob.state("pos", 2, initial=start)
        v = prob.control("v", 2, lb=-4.0, ub=4.0)
        ph = prob.phase("move", N=n_intervals, duration=duration)
        ph.ode(pos, v)
        ph.running_cost(ca.sumsqr(v))
        prob.final_state(pos, goal)
        return prob, ph, pos

    def check(plan, body):
        assert plan.success, plan.status
        np.testing.assert_allclose(plan.x("pos")[-1], goal, atol=1e-6)
        report = audit_plan(plan, [body], [obstacle], state="pos", factor=10)
        assert report.ok, report.to_dict()
        assert report.min_distance >= 0.0
        assert report.min_distance < margin + 1e-3  # the obstacle is active: the path hugs it
        return report

    return SimpleNamespace(
        N=n_intervals, T=duration, A=start, B=goal, CENTER=center, SIDE=side, SQUARE=square,
        OBSTACLE=obstacle, RADIUS=0.02, HALF=0.02, MARGIN=margin,
        guess_path=guess_path, point_problem=point_problem, check=check,
    )  # fmt: skip


# ----------------------------------------------------------------------------- robots

ARM3 = Path(__file__).resolve().parents[2] / "models" / "arm3" / "scene.xml"


@pytest.fixture(scope="session")
def arm3():
    """The three-link test arm of ``models/arm3`` as a Robot."""
    from toolkit.robot.model import Robot

    return Robot.from_mjcf(str(ARM3))


# ----------------------------------------------------------------------------- viz

VIZ_SCENE = Path(__file__).parent / "data" / "viz_scene.xml"


@pytest.fixture(scope="session")
def scene():
    """The small viz test scene (every drawable geom type, a cable flex) as a SceneModel."""
    from toolkit.viz.scene import load_scene

    return load_scene(VIZ_SCENE)


def _objects(cmds):
    return {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}


def _transforms(cmds):
    out = {}
    for c in cmds:
        if c["type"] == "set_transform":
            out[c["path"]] = np.array(c["matrix"]).reshape(4, 4).T  # three.js is column-major
    return out


def _clips(cmds):
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1
    return {a["path"]: {t["name"]: t for t in a["clip"]["tracks"]} for a in anims[0]["animations"]}


def _geometry(obj):
    (geom,) = obj["geometries"]
    return geom


def _vertices(geom):
    arr = geom["data"]["attributes"]["position"]["array"]
    return np.frombuffer(arr.data, dtype=np.float32).reshape(-1, 3)


def _material(obj):
    (mat,) = obj["materials"]
    return mat


@pytest.fixture(scope="session")
def payload() -> SimpleNamespace:
    """Readers of meshcat HTML commands: objects, transforms, clips, geometry, vertices."""
    return SimpleNamespace(
        objects=_objects,
        transforms=_transforms,
        clips=_clips,
        geometry=_geometry,
        vertices=_vertices,
        material=_material,
    )
