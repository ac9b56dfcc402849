"""Polytope separation through KKT conditions: counts, agreement with Coal, planar closed forms."""

import casadi as ca
import numpy as np
import pytest

from toolkit.errors import GeometryError
from toolkit.geometry import (
    CollisionBody,
    add_polytope_separation,
    box,
    convex_hull,
    kkt_point,
    polytope_kkt,
    prism,
    query,
    transform_vertices,
)
from toolkit.geometry.analytic import rot2
from toolkit.solve import SolveOptions, solve

RNG = np.random.default_rng(5)


def _solve_kkt_system(kkt):
    """Find a KKT point with Ipopt: equations = 0, a, ν >= 0, minimising Σ a_i ν_i (-> 0)."""
    names = ("a", "nu", "lam", "dsq")
    z = ca.vertcat(*[kkt.variables[k] for k in names])
    lbx = np.concatenate([kkt.bounds[k][0] for k in names])
    ubx = np.concatenate([kkt.bounds[k][1] for k in names])
    comp = sum(a * b for a, b in kkt.pairs)
    n1, n2 = kkt.n1, kkt.n2
    x0 = np.r_[np.full(n1, 1 / n1), np.full(n2, 1 / n2), np.ones(n1 + n2), 0.0, 0.0, 0.1]
    solver = ca.nlpsol(
        "kkt",
        "ipopt",
        {"x": z, "f": comp, "g": kkt.equations},
        {"print_time": False, "ipopt.print_level": 0, "ipopt.tol": 1e-12},
    )
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=0, ubg=0)
    assert solver.stats()["success"]
    zs = np.asarray(sol["x"]).ravel()
    return dict(zip(names, np.split(zs, np.cumsum([n1 + n2, n1 + n2, 2])), strict=True))


def test_kkt_system_has_the_published_variable_equation_and_pair_counts():
    for n1, n2, dim in ((4, 4, 2), (8, 6, 3), (5, 3, 2)):
        kkt = polytope_kkt(RNG.normal(size=(n1, dim)), RNG.normal(size=(n2, dim)))
        assert kkt.n_variables == 2 * (n1 + n2) + 3
        assert kkt.equations.numel() == n1 + n2 + 3
        assert len(kkt.pairs) == n1 + n2


@pytest.mark.parametrize("seed", range(4))
def test_solving_the_kkt_system_reproduces_coal_distance_between_3d_polytopes(seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(9, 3)) * 0.2
    B = rng.normal(size=(7, 3)) * 0.2 + rng.normal(size=3) * 0.2 + [1.0, 0, 0]
    ref = query(convex_hull(A), np.zeros(3), np.eye(3), convex_hull(B), np.zeros(3), np.eye(3))
    assert ref.distance > 0.05
    kkt = polytope_kkt(A, B)
    sol = _solve_kkt_system(kkt)
    assert np.sqrt(sol["dsq"][0]) == pytest.approx(ref.distance, abs=1e-6)
    assert np.max(sol["a"] * sol["nu"]) < 1e-8
    # the weights reproduce Coal's witness points (unique for generic polytopes)
    np.testing.assert_allclose(A.T @ sol["a"][:9], ref.point1, atol=1e-5)
    np.testing.assert_allclose(B.T @ sol["a"][9:], ref.point2, atol=1e-5)


def test_closed_form_kkt_point_satisfies_the_equations_for_planar_squares_at_symbolic_pose():
    square = 0.05 * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])
    pose = ca.SX.sym("pose", 3)
    V1 = transform_vertices(square, pose[:2], rot2(pose[2]))
    V2 = square * 2 + [0.4, 0.1]
    kkt = polytope_kkt(V1, V2)
    names = ("a", "nu", "lam", "dsq")
    res = ca.Function("res", [pose, *[kkt.variables[k] for k in names]], [kkt.equations])
    for p in ([0.0, 0.0, 0.3], [0.1, 0.3, -1.0], [0.6, -0.2, 2.0]):
        V1n = np.asarray(ca.Function("v", [pose], [V1])(p))
        point = kkt_point(V1n, V2)
        r = np.asarray(res(p, *[point[k] for k in names])).ravel()
        assert np.abs(r).max() < 1e-9
        assert point["nu"].min() >= -1e-12
        assert np.max(point["a"] * point["nu"]) < 1e-9
        T1 = np.eye(3)
        T1[:2, :2] = np.asarray(rot2(p[2]))
        ref = query(prism(square), np.r_[p[:2], 0], T1, prism(V2), np.zeros(3), np.eye(3))
        assert np.sqrt(point["dsq"][0]) == pytest.approx(max(ref.distance, 0.0), abs=1e-9)


def test_overlapping_polytopes_have_zero_qp_distance():
    A = RNG.normal(size=(6, 3)) * 0.3
    point = kkt_point(A, A + 0.05)
    assert point["dsq"][0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    "V1, V2, match",
    [
        (np.zeros((4, 4)), np.zeros((4, 3)), r"V1: expected shape \(n, 2\) or \(n, 3\)"),
        (np.zeros((4, 2)), np.zeros((4, 3)), "V1 is 2D but V2 is 3D"),
        (np.zeros((4, 3)), [[np.nan, 0, 0]], "V2: non-finite"),
        (np.zeros(4), np.zeros((4, 3)), "V1"),
    ],
)
def test_wrong_vertex_arrays_raise_geometry_error(V1, V2, match):
    with pytest.raises(GeometryError, match=match):
        polytope_kkt(V1, V2)


def test_add_polytope_separation_declares_the_counted_variables_rows_and_pairs_on_a_phase():
    from toolkit.geometry import add_polytope_separation
    from toolkit.problem import Problem

    prob = Problem("sep")
    pos = prob.state("pos", 2, initial=[0, 0])
    ph = prob.phase("move", N=5, duration=1.0)
    tri = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]])
    V1 = ca.repmat(ca.reshape(pos, 1, 2), 3, 1) + ca.DM(tri)
    V2 = np.array([[0.5, 0.0], [0.7, 0.0], [0.7, 0.2], [0.5, 0.2], [0.45, 0.1]])
    kkt = add_polytope_separation(ph, V1, V2, d_min=0.05, name="s")
    n1, n2 = 3, 5
    assert sum(b.size for b in ph.local_blocks) == 2 * (n1 + n2) + 3
    assert sum(e.numel() for e in ph.equations) == n1 + n2 + 3
    assert len(ph.pair_list()) == n1 + n2
    assert len(ph.constraints) == 1
    # the scaled rows vanish at the closed-form KKT point computed with the same scale
    names = ("a", "nu", "lam", "dsq")
    res = ca.Function("r", [pos, *[kkt.variables[k] for k in names]], [kkt.equations])
    p = np.array([0.1, 0.3])
    point = kkt_point(tri + p, V2, kkt.scale)
    assert np.abs(np.asarray(res(p, *[point[k] for k in names]))).max() < 1e-9
    with pytest.raises(GeometryError, match="d_min must be > 0"):
        add_polytope_separation(ph, V1, V2, d_min=0.0, name="t")


def test_box_passes_the_square_with_polytope_kkt_separation(passage):
    prob, ph, pos = passage.point_problem()
    local = passage.HALF * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])
    V1 = ca.repmat(ca.reshape(pos, 1, 2), 4, 1) + ca.DM(local)
    kkt = add_polytope_separation(ph, V1, passage.SQUARE, d_min=passage.MARGIN, name="sep")
    assert kkt.scale == pytest.approx(passage.SIDE * np.sqrt(2))  # the obstacle's size
    pts = [kkt_point(local + p, passage.SQUARE, kkt.scale) for p in passage.guess_path()[1:]]
    guess = {f"move_sep_{k}": np.array([pt[k] for pt in pts]) for k in ("a", "nu", "lam", "dsq")}
    plan = solve(
        prob, SolveOptions(ipopt={"max_iter": 500}), guess={"pos": passage.guess_path(), **guess}
    )
    assert plan.stats["max_complementarity_residual"] < 1e-6
    dsq = plan.y("move_sep_dsq")
    assert dsq.min() >= passage.MARGIN**2 - 1e-7
    passage.check(
        plan,
        CollisionBody.planar_point("box", box([2 * passage.HALF, 2 * passage.HALF, 0.5]), nq=2),
    )
