"""Blocks of variables: broadcasting of values and the checks of a declaration."""

import numpy as np
import pytest

from toolkit.blocks import as_column, new_block
from toolkit.errors import ProblemError, ShapeError
from toolkit.problem import Problem


def test_scalars_broadcast_and_sequences_keep_their_values():
    np.testing.assert_array_equal(as_column(2.5, 3, "v"), [2.5, 2.5, 2.5])
    np.testing.assert_array_equal(as_column([1, 2], 2, "v"), [1.0, 2.0])
    free = as_column([np.nan, 1.0], 2, "v", allow_nan=True)
    assert np.isnan(free[0]) and free[1] == 1.0


@pytest.mark.parametrize(
    "value, allow_nan, exc, words",
    [
        ([1, 2, 3], False, ShapeError, "expected 2 values, got 3"),
        ([1, np.nan], False, ProblemError, "NaN"),
        ([1, np.inf], True, ProblemError, "inf"),
        (None, False, ProblemError, "required"),
    ],
)
def test_bad_values_are_refused_with_the_name_of_what_they_are(value, allow_nan, exc, words):
    with pytest.raises(exc, match=f"'q' lb: .*{words}"):
        as_column(value, 2, "'q' lb", allow_nan=allow_nan)


@pytest.mark.parametrize(
    "build, exc, words",
    [
        (lambda p: p.state("x", 2, initial=[0, 0, 0]), ShapeError, "initial"),
        (lambda p: p.state("x", 2, guess=[0, np.nan]), ProblemError, "NaN"),
        (lambda p: p.state("x", 1, lb=1, ub=0), ProblemError, "lower bound"),
        (lambda p: p.state("x", 0), ShapeError, "positive integer"),
        (lambda p: p.state("2x", 1), ProblemError, "identifier"),
    ],
)
def test_bad_declarations_raise_errors_that_name_the_problem(build, exc, words):
    with pytest.raises(exc, match=words):
        build(Problem("bad"))


def test_a_state_block_gets_a_derivative_symbol_of_its_size():
    blk = new_block("q", "state", 3, lb=-1.0, ub=[1, 2, 3])
    assert blk.sym.shape == (3, 1) and blk.der.shape == (3, 1)
    np.testing.assert_array_equal(blk.lb, [-1, -1, -1])
    assert new_block("u", "control", 2).der is None
    with pytest.raises(ProblemError, match="kind"):
        new_block("z", "latent", 1)
