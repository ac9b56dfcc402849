"""toolkit.batch dataset: resume without duplicates (also after SIGKILL), corruption named."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from toolkit.batch import Dataset, DatasetError, Item, Outcome, make_items, run_batch


def square(item: Item) -> Outcome:
    """A cheap item: a small array from its seed as a JSON file."""
    x = np.random.default_rng(item.seed).uniform(size=8)
    return Outcome(True, {"sum": float(x.sum())}, {"out": {"x": x}}, None)


def _index(root) -> list[dict]:
    return [json.loads(s) for s in (root / "index.jsonl").read_text().splitlines()]


def test_a_stopped_batch_resumes_and_completes_every_item_exactly_once(tmp_path):
    items = make_items(9, 0)
    first = run_batch(square, items, tmp_path, backend="serial", progress=False, stop_after=4)
    assert (first["ran"], first["finished"], first["missing"]) == (4, 4, 5)
    done_before = {r["id"]: r["finished_unix"] for r in _index(tmp_path)}
    second = run_batch(square, items, tmp_path, backend="process", workers=2, progress=False)
    assert (second["ran"], second["skipped"], second["finished"]) == (5, 4, 9)
    lines = _index(tmp_path)
    assert sorted(r["id"] for r in lines) == [it.id for it in items]  # no id twice
    for r in lines:  # the first run's lines are untouched, nothing recomputed
        if r["id"] in done_before:
            assert r["finished_unix"] == done_before[r["id"]]
    third = run_batch(square, items, tmp_path, backend="serial", progress=False)
    assert third["ran"] == 0 and len(_index(tmp_path)) == 9


def test_more_items_later_extend_the_same_folder(tmp_path):
    run_batch(square, make_items(3, 5), tmp_path, {"k": 1}, backend="serial", progress=False)
    res = run_batch(square, make_items(6, 5), tmp_path, {"k": 1}, backend="serial",
                    progress=False)  # fmt: skip
    assert (res["ran"], res["skipped"], res["finished"]) == (3, 3, 6)


def test_a_folder_of_other_settings_is_refused(tmp_path):
    run_batch(square, make_items(2, 0), tmp_path, {"k": 1}, backend="serial", progress=False)
    with pytest.raises(DatasetError, match="holds a batch of other settings"):
        run_batch(square, make_items(2, 0), tmp_path, {"k": 2}, backend="serial", progress=False)


DRIVER = """
import sys, time
import numpy as np
from toolkit.batch import Outcome, make_items, run_batch

def slow(item):
    time.sleep(0.15)
    x = np.random.default_rng(item.seed).uniform(size=4)
    return Outcome(True, {{"sum": float(x.sum())}}, {{"out": {{"x": x}}}}, None)

if __name__ == "__main__":
    run_batch(slow, make_items({n}, 11), sys.argv[1], backend="{backend}", workers=2,
              progress=False)
"""


@pytest.mark.parametrize("backend", ["serial", "process"])
def test_a_driver_killed_with_sigkill_leaves_a_dataset_the_rerun_completes(tmp_path, backend):
    n = 24
    script = tmp_path / "driver.py"
    script.write_text(textwrap.dedent(DRIVER.format(n=n, backend=backend)))
    out = tmp_path / "data"
    proc = subprocess.Popen([sys.executable, str(script), str(out)], start_new_session=True)
    index = out / "index.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if index.exists() and index.read_text().count("\n") >= n // 3:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    killed = [json.loads(s) for s in index.read_text().splitlines() if s.endswith("}")]
    assert n // 3 <= len(killed) < n, "the kill must land half way"
    subprocess.run([sys.executable, str(script), str(out)], check=True, timeout=300)
    lines = _index(out)
    assert sorted(r["id"] for r in lines) == [it.id for it in make_items(n, 11)]
    before = {r["id"]: r["finished_unix"] for r in killed}
    assert all(r["finished_unix"] == before[r["id"]] for r in lines if r["id"] in before)
    ds = Dataset(out)
    assert ds.verify() == {}
    for it in make_items(n, 11):
        x = np.random.default_rng(it.seed).uniform(size=4)
        assert np.array_equal(ds.read_json(it.id, "out")["x"], x)
    assert not list(out.glob("**/.*.tmp"))
    if _group_alive(proc.pid):  # orphaned workers of the killed driver, if still there
        os.killpg(proc.pid, signal.SIGKILL)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_a_corrupted_file_is_reported_by_name_and_repair_redoes_only_its_item(tmp_path):
    items = make_items(4, 2)
    run_batch(square, items, tmp_path, backend="serial", progress=False)
    victim = tmp_path / "out" / "000002.json"
    victim.write_text(victim.read_text().replace("0.", "1.", 1))
    assert list(Dataset(tmp_path).verify()) == ["000002"]
    with pytest.raises(DatasetError, match=r"out/000002\.json: corrupt"):
        run_batch(square, items, tmp_path, backend="serial", progress=False)
    (tmp_path / "out" / "000001.json").unlink()
    with pytest.raises(DatasetError, match=r"2 dataset file\(s\).*000001\.json: missing"):
        run_batch(square, items, tmp_path, backend="serial", progress=False)
    res = run_batch(square, items, tmp_path, backend="serial", progress=False, repair=True)
    assert res["ran"] == 2 and Dataset(tmp_path).verify() == {}


def test_an_unreadable_json_file_names_itself(tmp_path):
    run_batch(square, make_items(1, 0), tmp_path, backend="serial", progress=False)
    (tmp_path / "out" / "000000.json").write_text("{not json")
    with pytest.raises(DatasetError, match=r"000000\.json is corrupt or unreadable"):
        Dataset(tmp_path).read_json("000000", "out")


def test_a_cut_short_last_index_line_is_dropped_and_its_item_done_again(tmp_path):
    items = make_items(3, 4)
    run_batch(square, items, tmp_path, backend="serial", progress=False)
    data = (tmp_path / "index.jsonl").read_bytes()
    (tmp_path / "index.jsonl").write_bytes(data[: len(data) - 40])  # killed while appending
    (tmp_path / "out" / ".000001.json.abc.tmp").write_text("half")  # an interrupted write
    res = run_batch(square, items, tmp_path, backend="serial", progress=False)
    assert res["ran"] == 1 and len(_index(tmp_path)) == 3
    assert not (tmp_path / "out" / ".000001.json.abc.tmp").exists()


def test_a_corrupt_line_inside_the_index_is_named(tmp_path):
    run_batch(square, make_items(3, 4), tmp_path, backend="serial", progress=False)
    lines = (tmp_path / "index.jsonl").read_text().splitlines()
    lines[1] = lines[1][:20]
    (tmp_path / "index.jsonl").write_text("\n".join(lines) + "\n")
    with pytest.raises(DatasetError, match=r"index\.jsonl: line 2 is corrupt"):
        Dataset(tmp_path)


def test_failed_items_run_again_only_when_asked(tmp_path):
    bad = make_items(3, 6, {"fail": "000001"})
    run_batch(flaky, bad, tmp_path, backend="serial", progress=False)
    again = run_batch(flaky, bad, tmp_path, backend="serial", progress=False)
    assert again["ran"] == 0 and again["failed"] == 1
    fixed = make_items(3, 6, {"fail": None})
    res = run_batch(flaky, fixed, tmp_path, backend="serial", progress=False, retry_failed=True)
    assert (res["ran"], res["failed"], res["done"]) == (1, 0, 3)
    assert Dataset(tmp_path).records["000001"]["status"] == "done"  # the last line counts


def flaky(item: Item) -> Outcome:
    """Raises for the id in params["fail"]."""
    if item.params.get("fail") == item.id:
        raise RuntimeError("flaky")
    return square(item)
