"""The decision-vector layout: segments, shared switch nodes, reading and writing trajectories."""

import casadi as ca
import numpy as np
import pytest

from toolkit.errors import ProblemError, ShapeError
from toolkit.layout import RADAU_TAU, Layout, Segment
from toolkit.problem import Problem
from toolkit.transcription import Transcription


def two_phase(scheme_b="implicit_euler"):
    prob = Problem("two")
    x = prob.state("x", 2, initial=[0.0, 0.0])
    u = prob.control("u", 1)
    prob.parameter("k", 1, lb=0.0, ub=2.0)
    a = prob.phase("a", N=3, duration=1.0)
    b = prob.phase("b", N=4, duration=1.0, scheme=scheme_b)
    for ph in (a, b):
        ph.ode(x, ca.vertcat(x[1], u))
    a.algebraic("lam", 1, lb=0.0)
    return Transcription(prob).layout


def test_a_segment_is_a_column_major_matrix_in_the_vector():
    seg = Segment(("p", "X"), offset=2, rows=2, cols=3)
    w = np.zeros(10)
    mat = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    seg.write(w, mat)
    np.testing.assert_array_equal(w[2:8], [1, 4, 2, 5, 3, 6])
    np.testing.assert_array_equal(seg.read(w), mat)


def test_segments_tile_the_vector_and_later_phases_share_their_first_node():
    lay = two_phase()
    segs = sorted(lay.segments.values(), key=lambda s: s.offset)
    assert segs[0].offset == 0 and all(
        a.stop == b.offset for a, b in zip(segs, segs[1:], strict=False)
    )
    assert segs[-1].stop == lay.size
    assert lay.segment("a", "X").cols == 4 and lay.segment("b", "X").cols == 4  # N+1, N
    w = np.arange(lay.size, dtype=float)
    xa, xb = lay.get(w, "x", "a"), lay.get(w, "x", "b")
    np.testing.assert_array_equal(xa[-1], xb[0])  # the switch node is stored once
    assert lay.get(w, "x").shape == (3 + 4 + 1, 2)


def test_set_then_get_returns_the_values_and_resamples_other_lengths():
    lay = two_phase()
    w = np.zeros(lay.size)
    traj = np.column_stack([np.linspace(0, 1, 4), np.linspace(1, 2, 4)])
    lay.set(w, "x", traj, "a")
    np.testing.assert_allclose(lay.get(w, "x", "a"), traj)
    lay.set(w, "u", np.array([[0.0], [3.0]]), "b")  # 2 samples onto 4 interval ends
    np.testing.assert_allclose(lay.get(w, "u", "b")[:, 0], np.linspace(0, 3, 4))
    lay.set(w, "k", 1.5, "a")
    assert lay.get(w, "k")[0] == 1.5


def test_radau_inner_states_are_interpolated_at_the_collocation_points():
    lay = two_phase("radau3")
    w = np.zeros(lay.size)
    nodes = np.column_stack([np.arange(5.0) ** 1, 2 * np.arange(5.0)])
    lay.set(w, "x", nodes, "b")
    inner = lay.segment("b", "Xc").read(w)  # (2, 2N): two points per interval
    expected = np.concatenate([k + RADAU_TAU[1:3] for k in range(4)])
    np.testing.assert_allclose(inner[0], expected)
    np.testing.assert_allclose(inner[1], 2 * expected)


def test_unknown_names_phases_and_bad_shapes_are_refused():
    lay = two_phase()
    w = np.zeros(lay.size)
    with pytest.raises(ProblemError, match="no trajectory named 'lam' in phase 'b'"):
        lay.get(w, "lam", "b")
    with pytest.raises(ProblemError, match="unknown phase"):
        lay.get(w, "x", "c")
    with pytest.raises(ShapeError, match="expected shape"):
        lay.set(w, "x", np.zeros((4, 3)), "a")
    with pytest.raises(ProblemError, match="NaN"):
        lay.set(w, "u", np.nan, "a")
    assert isinstance(Layout(), Layout) and lay.has("lam", "a") and not lay.has("lam", "b")
