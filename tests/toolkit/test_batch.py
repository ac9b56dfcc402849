"""toolkit.batch runner: backends agree, failures are recorded, results in order, seeds."""

import ctypes
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from toolkit.batch import (
    Item,
    Outcome,
    execute,
    format_summary,
    make_items,
    percentiles,
    run_batch,
    run_parallel,
    run_seeds,
    summarize,
    summary,
)
from toolkit.errors import SolverError, SolverOptionError


def noisy_mean(seed: int) -> float:
    """A run that depends only on its seed (module level: picklable)."""
    return float(np.random.default_rng(seed).normal(size=100).mean())


def sample(item: Item) -> Outcome:
    """An item whose record and file depend on its seed only; it can raise or die on request."""
    mode = item.params.get("fail", {}).get(item.id)
    if mode == "raise":
        raise ValueError(f"bad item {item.id}")
    if mode == "exit":
        os._exit(3)
    if mode == "segv":
        ctypes.string_at(0)  # reads address 0: SIGSEGV
    x = np.random.default_rng(item.seed).normal(size=50)
    return Outcome(bool(x.mean() > 0), {"mean": float(x.mean())}, {"data": {"x": x}}, 0.01)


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


def test_items_get_zero_padded_ids_and_the_derived_seeds():
    items = make_items(3, 7, {"k": 1})
    assert [it.id for it in items] == ["000000", "000001", "000002"]
    assert [it.seed for it in items] == run_seeds(7, 3)
    assert all(it.params == {"k": 1} for it in items)


def test_an_unknown_backend_is_a_clear_error():
    with pytest.raises(SolverOptionError, match="unknown backend 'threads'"):
        run_parallel(abs, [1], backend="threads", progress=False)


def test_a_function_workers_cannot_import_is_refused_before_any_item_runs(tmp_path):
    items = make_items(3, 0)
    with pytest.raises(SolverOptionError, match="lambda or a nested function"):
        list(execute(lambda item: item.seed, items, backend="process"))
    code = (
        "from toolkit.batch import make_items, run_batch\n"
        "def f(item):\n    return None\n"
        f"run_batch(f, make_items(2, 0), {str(tmp_path / 'ds')!r}, backend='process')\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)  # fmt: skip
    assert run.returncode == 1 and "f is defined in an interactive session" in run.stderr
    assert "worker died" not in run.stderr + run.stdout
    # the serial backend runs in this process: any function will do
    assert [d.value for d in execute(lambda item: item.seed, items, backend="serial")] == [
        it.seed for it in items
    ]


def test_serial_and_process_datasets_hold_the_same_records_and_files(tmp_path):
    items = make_items(5, 1)
    a = run_batch(sample, items, tmp_path / "a", backend="serial", progress=False)
    b = run_batch(sample, items, tmp_path / "b", backend="process", workers=2, progress=False)
    assert a["done"] == b["done"] == 5 and a["succeeded"] == b["succeeded"]
    for it in items:
        ra = json.loads((tmp_path / "a" / "data" / f"{it.id}.json").read_text())
        rb = json.loads((tmp_path / "b" / "data" / f"{it.id}.json").read_text())
        x = np.random.default_rng(it.seed).normal(size=50)
        assert ra == rb and np.array_equal(ra["x"], x)
    lines = [json.loads(s) for s in (tmp_path / "b" / "index.jsonl").read_text().splitlines()]
    assert sorted(r["id"] for r in lines) == [it.id for it in items]
    for r in lines:
        x = np.random.default_rng(r["seed"]).normal(size=50)
        assert r["result"]["mean"] == float(x.mean()) and r["success"] == bool(x.mean() > 0)
        assert r["files"] == {"data": f"data/{r['id']}.json"} and r["error"] is None


@pytest.mark.parametrize(
    ("mode", "expected"),
    [
        ("raise", "ValueError: bad item 000002"),
        ("exit", "worker died: exit code 3"),
        ("segv", "worker died: killed by SIGSEGV"),
    ],
)
def test_an_item_that_raises_or_kills_its_worker_fails_alone_and_the_batch_goes_on(
    tmp_path, mode, expected
):
    items = make_items(6, 2, {"fail": {"000002": mode}})
    res = run_batch(sample, items, tmp_path, backend="process", workers=2, progress=False)
    assert (res["done"], res["failed"], res["missing"]) == (5, 1, 0)
    recs = {json.loads(s)["id"]: json.loads(s) for s in open(tmp_path / "index.jsonl")}
    bad = recs["000002"]
    assert bad["status"] == "failed" and bad["error"].startswith(expected)
    assert bad["files"] == {} and not (tmp_path / "data" / "000002.json").exists()
    assert all(recs[i]["status"] == "done" for i in recs if i != "000002")
    assert res["errors"][0]["count"] == 1


def test_run_parallel_replaces_a_dead_worker_and_reports_its_item():
    items = make_items(4, 3, {"fail": {"000001": "exit"}})
    got = run_parallel(sample, items, "process", 2, progress=False,
                       on_failure=lambda item, err: (item.id, err))  # fmt: skip
    assert got[1] == ("000001", "worker died: exit code 3")
    assert [g.record["mean"] for i, g in enumerate(got) if i != 1] == [
        float(np.random.default_rng(it.seed).normal(size=50).mean())
        for i, it in enumerate(items)
        if i != 1
    ]
    with pytest.raises(SolverError, match="item 1 failed: worker died"):
        run_parallel(sample, items, "process", 2, progress=False)


def test_execute_yields_every_item_once_with_its_worker_time():
    items = make_items(7, 4)
    done = list(execute(sample, items, "process", workers=2))
    assert sorted(d.key for d in done) == list(range(7))
    assert all(d.ok and d.time_s >= 0 for d in done)


def test_a_function_that_returns_no_outcome_fails_its_item_with_the_reason(tmp_path):
    res = run_batch(noisy_mean_item, make_items(2, 5), tmp_path, backend="serial", progress=False)
    assert res["failed"] == 2
    rec = json.loads(open(tmp_path / "index.jsonl").readline())
    assert rec["error"] == "the item function returned float, not an Outcome"


def noisy_mean_item(item: Item) -> float:
    """Returns a number, not an Outcome."""
    return noisy_mean(item.seed)


def test_the_batch_summary_counts_items_and_takes_percentiles_of_the_finished():
    recs = [
        {"status": "done", "success": True, "error": None, "solve_time_s": 1.0, "time_s": 2.0},
        {"status": "done", "success": False, "error": None, "solve_time_s": 3.0, "time_s": 4.0},
        {"status": "failed", "success": False, "error": "worker died: exit code 3",
         "solve_time_s": None, "time_s": None},
        {"status": "failed", "success": False, "error": "ValueError: x (at f.py:3)",
         "solve_time_s": None, "time_s": 0.5},
    ]  # fmt: skip
    s = summary(recs, total=5)
    assert (s["items"], s["finished"], s["done"], s["failed"], s["missing"]) == (5, 4, 2, 2, 1)
    assert s["succeeded"] == 1 and s["success_rate"] == 0.2
    assert s["solve_time_s"]["p50"] == 2.0 and s["solve_time_s"]["max"] == 3.0
    assert s["solve_time_s"]["p90"] == pytest.approx(2.8)  # 1 + 0.9 * (3 - 1)
    assert s["item_time_s"]["p50"] == 2.0 and s["time_per_item_s"] == pytest.approx(6.5 / 3)
    assert {e["error"] for e in s["errors"]} == {"worker died: exit code 3", "ValueError: x"}
    text = format_summary(s)
    assert "5 items: 1 succeeded (20.0%), 2 done, 2 failed, 1 missing" in text
    assert percentiles([]) == {"p50": None, "p90": None, "p99": None, "max": None}


def test_estimation_statistics_are_the_percentiles_of_the_runs():
    runs = [
        {"solved": True, "nrmse": 1.0, "nrmse_noise_floor": 0.5, "rel_error": {"m": 0.1}},
        {"solved": True, "nrmse": 2.0, "nrmse_noise_floor": 1.0, "rel_error": {"m": 0.3}},
        {"solved": False, "nrmse": 4.0, "nrmse_noise_floor": 1.0, "rel_error": {"m": 0.2}},
        {"solved": True, "nrmse": 3.0, "nrmse_noise_floor": 0.0, "rel_error": {"m": 0.4}},
    ]
    s = summarize(runs, ["m"])
    assert (s["runs"], s["solved"]) == (4, 3)
    assert s["nrmse_median"] == 2.5 and s["nrmse_p10"] == pytest.approx(1.3)
    assert s["nrmse_to_floor_median"] == 2.0  # ratios 2, 2, 4; the zero floor gives NaN
    assert s["rel_error_median"]["m"] == pytest.approx(0.25) and s["rel_error_max"]["m"] == 0.4
    empty = summarize([], ["m"])
    assert empty["runs"] == 0 and empty["nrmse_median"] is None
