"""toolkit.batch on Ray (one local instance on loopback for the module): same results, failures."""

import ctypes
import json
import os

import numpy as np
import pytest

from toolkit.batch import Item, Outcome, make_items, run_batch, run_parallel
from toolkit.batch.ray_backend import start

# Ray is a test dependency (the [test] extra): these tests run, never skip, in CI.


@pytest.fixture(scope="module")
def ray_local():
    ray = start(workers=2)
    yield ray
    ray.shutdown()


def draw(item: Item) -> Outcome:
    """Seeded numbers as record and file; raises, exits or segfaults on request."""
    mode = item.params.get("fail", {}).get(item.id)
    if mode == "raise":
        raise ValueError(f"bad item {item.id}")
    if mode == "exit":
        os._exit(3)
    if mode == "segv":
        ctypes.string_at(0)
    x = np.random.default_rng(item.seed).normal(size=20)
    return Outcome(bool(x[0] > 0), {"mean": float(x.mean())}, {"data": {"x": x}}, 0.0)


def test_the_local_instance_listens_on_loopback_only(ray_local):
    nodes = ray_local.nodes()
    assert [n["NodeManagerAddress"] for n in nodes] == ["127.0.0.1"]
    assert ray_local.cluster_resources()["CPU"] == 2


def test_ray_serial_and_process_backends_write_the_same_dataset(ray_local, tmp_path):
    items = make_items(6, 9)
    for backend in ("serial", "process", "ray"):
        run_batch(draw, items, tmp_path / backend, backend=backend, workers=2, progress=False)
    recs = {}
    for backend in ("serial", "process", "ray"):
        lines = [json.loads(s) for s in open(tmp_path / backend / "index.jsonl")]
        recs[backend] = {r["id"]: (r["seed"], r["success"], r["result"], r["sha256"])
                         for r in lines}  # fmt: skip
    assert recs["serial"] == recs["process"] == recs["ray"]
    assert len(recs["ray"]) == 6
    x = np.random.default_rng(items[3].seed).normal(size=20)
    assert recs["ray"][items[3].id][2]["mean"] == float(x.mean())


def test_on_ray_an_item_that_raises_or_kills_its_worker_fails_alone(ray_local, tmp_path):
    fail = {"000001": "raise", "000003": "exit", "000004": "segv"}
    items = make_items(6, 1, {"fail": fail})
    res = run_batch(draw, items, tmp_path, backend="ray", progress=False)
    assert (res["done"], res["failed"]) == (3, 3)
    recs = {json.loads(s)["id"]: json.loads(s) for s in open(tmp_path / "index.jsonl")}
    assert recs["000001"]["error"].startswith("ValueError: bad item 000001")
    assert recs["000003"]["error"].startswith("worker died")
    assert recs["000004"]["error"].startswith("worker died")
    assert all(recs[i]["status"] == "done" for i in ("000000", "000002", "000005"))


def test_a_stopped_ray_batch_resumes_without_duplicates(ray_local, tmp_path):
    items = make_items(8, 3)
    first = run_batch(draw, items, tmp_path, backend="ray", progress=False, stop_after=3)
    second = run_batch(draw, items, tmp_path, backend="ray", progress=False)
    assert first["ran"] == 3 and (second["ran"], second["finished"]) == (5, 8)
    ids = [json.loads(s)["id"] for s in open(tmp_path / "index.jsonl")]
    assert sorted(ids) == [it.id for it in items]


def test_run_parallel_on_ray_returns_results_in_item_order(ray_local):
    items = make_items(5, 2)
    got = run_parallel(draw, items, backend="ray", progress=False)
    assert [g.record for g in got] == [draw(it).record for it in items]


CLUSTER = """
import json, os, sys
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
os.environ["RAY_AUTH_MODE"] = "disabled"
from ray.cluster_utils import Cluster
from toolkit.batch import make_items, run_batch
from test_batch_ray import draw

if __name__ == "__main__":
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    cluster.add_node(num_cpus=1)
    try:
        res = run_batch(draw, make_items(4, 8), sys.argv[1], backend="ray",
                        ray_address=cluster.address, progress=False)
        import ray
        nodes = sorted(n["NodeManagerAddress"] for n in ray.nodes() if n["Alive"])
        print(json.dumps({"done": res["done"], "nodes": nodes}))
    finally:
        import ray
        ray.shutdown()
        cluster.shutdown()
"""


@pytest.mark.slow
def test_a_running_two_node_cluster_is_used_by_its_address(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    script = tmp_path / "cluster.py"
    script.write_text(CLUSTER)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).parent), *sys.path]))
    out = subprocess.run([sys.executable, str(script), str(tmp_path / "ds")], env=env,
                         capture_output=True, text=True, timeout=300, check=True)  # fmt: skip
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got == {"done": 4, "nodes": ["127.0.0.1", "127.0.0.1"]}
    lines = [json.loads(s) for s in open(tmp_path / "ds" / "index.jsonl")]
    for r in lines:
        x = np.random.default_rng(r["seed"]).normal(size=20)
        assert r["result"]["mean"] == float(x.mean())
