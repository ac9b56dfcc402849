"""A point/box moving in the plane from A to B past a square, with each obstacle formulation."""

import casadi as ca
import numpy as np
import pytest

from toolkit.geometry import (
    CollisionBody,
    Obstacle,
    add_polytope_separation,
    audit_plan,
    audit_trajectory,
    box,
    disk_polygon,
    distance_function,
    kkt_point,
    sphere,
)
from toolkit.problem import Problem
from toolkit.solve import SolveOptions, solve

N, T = 30, 1.0
A, B = np.array([0.0, 0.0]), np.array([1.0, 0.0])
CENTER, SIDE = np.array([0.5, 0.03]), 0.2
SQUARE = CENTER + SIDE / 2 * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])
OBSTACLE = Obstacle.planar_box("square", CENTER, [SIDE, SIDE])
RADIUS, HALF, MARGIN = 0.02, 0.02, 0.03  # disk radius, box half side, planned clearance [m]


def _guess_path():
    s = np.linspace(0.0, 1.0, N + 1)
    return np.c_[s, 0.25 * np.sin(np.pi * s)]


def _point_problem():
    prob = Problem("pass_square")
    pos = prob.state("pos", 2, initial=A)
    v = prob.control("v", 2, lb=-4.0, ub=4.0)
    ph = prob.phase("move", N=N, duration=T)
    ph.ode(pos, v)
    ph.running_cost(ca.sumsqr(v))
    prob.final_state(pos, B)
    return prob, ph, pos


def _check(plan, body):
    assert plan.success, plan.status
    np.testing.assert_allclose(plan.x("pos")[-1], B, atol=1e-6)
    report = audit_plan(plan, [body], [OBSTACLE], state="pos", factor=10)
    assert report.ok, report.to_dict()
    assert report.min_distance >= 0.0
    assert report.min_distance < MARGIN + 1e-3  # the obstacle is active: the path hugs it
    return report


def test_disk_passes_the_square_with_the_analytic_point_polygon_distance():
    prob, ph, pos = _point_problem()
    ph.path(MARGIN - disk_polygon(pos, RADIUS, SQUARE))
    plan = solve(prob, guess={"pos": _guess_path()})
    _check(plan, CollisionBody.planar_point("disk", sphere(RADIUS), nq=2))


def test_box_passes_the_square_with_polytope_kkt_separation():
    prob, ph, pos = _point_problem()
    local = HALF * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])
    V1 = ca.repmat(ca.reshape(pos, 1, 2), 4, 1) + ca.DM(local)
    kkt = add_polytope_separation(ph, V1, SQUARE, d_min=MARGIN, name="sep")
    assert kkt.scale == pytest.approx(SIDE * np.sqrt(2))  # the obstacle's size
    pts = [kkt_point(local + p, SQUARE, kkt.scale) for p in _guess_path()[1:]]
    guess = {f"move_sep_{k}": np.array([pt[k] for pt in pts]) for k in ("a", "nu", "lam", "dsq")}
    plan = solve(prob, SolveOptions(ipopt={"max_iter": 500}), guess={"pos": _guess_path(), **guess})
    assert plan.stats["max_complementarity_residual"] < 1e-6
    dsq = plan.y("move_sep_dsq")
    assert dsq.min() >= MARGIN**2 - 1e-7
    _check(plan, CollisionBody.planar_point("box", box([2 * HALF, 2 * HALF, 0.5]), nq=2))


def test_disk_passes_the_square_with_the_coal_signed_distance_callback():
    # Problem expressions are SX and cannot call a Callback, so this builds the same implicit
    # Euler NLP by hand (MX) with the Coal distance on every node.
    body = CollisionBody.planar_point("disk", sphere(RADIUS), nq=2)
    dist = distance_function(body, OBSTACLE).map(N)
    X = ca.MX.sym("X", 2, N + 1)
    U = ca.MX.sym("U", 2, N)
    h = T / N
    g = [X[:, 0] - A, ca.vec(X[:, 1:] - X[:, :-1] - h * U), X[:, N] - B, dist(X[:, 1:]).T]
    lbg = np.r_[np.zeros(2 + 2 * N + 2), np.full(N, MARGIN)]
    ubg = np.r_[np.zeros(2 + 2 * N + 2), np.full(N, np.inf)]
    nlp = {"x": ca.vertcat(ca.vec(X), ca.vec(U)), "f": h * ca.sumsqr(U), "g": ca.vertcat(*g)}
    solver = ca.nlpsol("s", "ipopt", nlp, {"print_time": False, "ipopt.print_level": 0})
    x0 = np.r_[_guess_path().ravel(), np.zeros(2 * N)]
    bounds = np.r_[np.full(2 * (N + 1), np.inf), np.full(2 * N, 4.0)]
    sol = solver(x0=x0, lbx=-bounds, ubx=bounds, lbg=lbg, ubg=ubg)
    assert solver.stats()["success"]
    q = np.asarray(sol["x"]).ravel()[: 2 * (N + 1)].reshape(N + 1, 2)
    report = audit_trajectory([body], [OBSTACLE], np.linspace(0, T, N + 1), q, factor=10)
    assert 0.0 <= report.min_distance < MARGIN + 1e-3
    # same optimum as the analytic formulation (the same distance, computed two ways)
    prob, ph, pos = _point_problem()
    ph.path(MARGIN - disk_polygon(pos, RADIUS, SQUARE))
    plan = solve(prob, guess={"pos": _guess_path()})
    np.testing.assert_allclose(q, plan.x("pos"), atol=1e-4)
    assert float(sol["f"]) == pytest.approx(plan.stats["objective"], rel=1e-5)
