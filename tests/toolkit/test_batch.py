"""toolkit.batch: parallel runs in item order, derived seeds, statistics of run summaries."""

import importlib.util

import numpy as np
import pytest

from toolkit.batch import run_parallel, run_seeds, summarize
from toolkit.errors import SolverOptionError


def noisy_mean(seed: int) -> float:
    """A run that depends only on its seed (module level: picklable)."""
    return float(np.random.default_rng(seed).normal(size=100).mean())


def test_results_come_back_in_item_order_and_equal_across_backends():
    seeds = run_seeds(3, 6)
    serial = run_parallel(noisy_mean, seeds, backend="serial", progress=False)
    pooled = run_parallel(noisy_mean, seeds, backend="process", workers=2, progress=False)
    assert serial == pooled == [noisy_mean(s) for s in seeds]


def test_derived_seeds_are_reproducible_distinct_and_depend_on_the_master_seed():
    a, b = run_seeds(7, 5), run_seeds(7, 5)
    assert a == b and len(set(a)) == 5
    assert run_seeds(8, 5) != a
    assert run_seeds([7, 1], 5) != run_seeds([7, 2], 5)
    assert run_seeds(7, 3) == a[:3]  # more runs extend the list, they do not reshuffle it


def test_an_unknown_backend_is_a_clear_error():
    with pytest.raises(SolverOptionError, match="unknown backend 'threads'"):
        run_parallel(abs, [1], backend="threads", progress=False)


@pytest.mark.skipif(importlib.util.find_spec("ray") is not None, reason="ray is installed")
def test_ray_backend_without_ray_is_a_clear_error():
    with pytest.raises(SolverOptionError, match="needs Ray"):
        run_parallel(abs, [1, -2], backend="ray", progress=False)


def test_summary_statistics_are_the_percentiles_of_the_runs():
    runs = [
        {"solved": True, "nrmse": 1.0, "nrmse_noise_floor": 0.5, "rel_error": {"m": 0.1}},
        {"solved": True, "nrmse": 2.0, "nrmse_noise_floor": 1.0, "rel_error": {"m": 0.3}},
        {"solved": False, "nrmse": 4.0, "nrmse_noise_floor": 1.0, "rel_error": {"m": 0.2}},
        {"solved": True, "nrmse": 3.0, "nrmse_noise_floor": 0.0, "rel_error": {"m": 0.4}},
    ]
    s = summarize(runs, ["m"])
    assert (s["runs"], s["solved"]) == (4, 3)
    assert s["nrmse_median"] == 2.5  # (2 + 3) / 2
    assert s["nrmse_p10"] == pytest.approx(1.3)  # sorted 1, 2, 3, 4: 1 + 0.3 * (2 - 1)
    assert s["noise_floor_median"] == 0.75
    assert s["nrmse_to_floor_median"] == 2.0  # ratios 2, 2, 4; the zero floor gives NaN
    assert s["rel_error_median"]["m"] == pytest.approx(0.25)
    assert s["rel_error_max"]["m"] == 0.4


def test_summary_of_no_runs_has_no_statistics():
    s = summarize([], ["m"])
    assert s["runs"] == 0 and s["nrmse_median"] is None and s["rel_error_max"]["m"] is None
