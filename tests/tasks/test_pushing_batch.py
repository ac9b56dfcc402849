"""Random pushes in bulk: tasks drawn per seed, plans and reports in the dataset, backends agree."""

import json
from dataclasses import replace

import numpy as np
import pytest

from tasks.pushing import load_model, pusher_reference, random_tasks, replay
from tasks.pushing.batch import (
    PushBatch,
    batch_config,
    draw_task,
    push_item,
    push_items,
    succeeded,
)
from tasks.pushing.batch_cli import main
from tasks.pushing.geometry import as_row
from toolkit.batch import Dataset, run_batch
from toolkit.errors import ProblemError
from toolkit.plan import Plan

SHORT = PushBatch(duration=4.0, N=40, half_size=0.2)  # short pushes: quick MuJoCo replays


def test_a_seed_draws_the_push_that_random_tasks_draws_for_it():
    for seed in (3, 17):
        ref = random_tasks(1, seed, half_size=0.2, duration=4.0)[0]
        task = draw_task(seed, SHORT)
        assert task.goal == ref.goal and task.faces == ref.faces and task.N == 40
        assert [as_row(o) for o in task.obstacles] == [as_row(o) for o in ref.obstacles]
        assert len(task.obstacles) == 2
        assert task.name == f"push_{seed}"


def test_the_stored_plan_replays_in_mujoco_to_the_stored_report():
    item = push_items(1, 0, SHORT)[0]
    out = push_item(item)
    rep = out.files["report"]
    assert out.success and rep["status"] == "solved" and rep["closed_loop"] is None
    task = draw_task(item.seed, SHORT)
    scene = load_model(task)
    plan = out.files["plan"]
    _, sim = replay(scene, pusher_reference(plan, task, scene.params))
    assert sim["final_position_error_m"] == rep["sim"]["final_position_error_m"]
    assert out.record["open_loop_position_error_m"] == rep["sim"]["final_position_error_m"]
    assert rep["min_clearance_m"] > 0 and rep["max_complementarity_residual"] <= 1e-6
    assert plan.meta["goal"] == list(task.goal)


def test_closed_loop_items_count_as_success_only_within_the_tolerances():
    settings = replace(SHORT, closed_loop=True)
    out = push_item(push_items(1, 0, settings)[0])
    rep = out.files["report"]
    cl = rep["closed_loop"]
    assert rep["sim"] is None and rep["status"] == "solved"
    assert out.success == (cl["final_position_error_m"] <= 0.02
                           and cl["final_heading_error_rad"] <= np.radians(5))  # fmt: skip
    assert out.record["closed_loop_position_error_m"] == cl["final_position_error_m"]
    err = cl["final_position_error_m"]
    for tol, expected in ((0.5 * err, False), (2 * err, cl["final_heading_error_rad"] <= 0.1)):
        strict = replace(settings, position_tol=tol, heading_tol=0.1)
        assert succeeded(True, rep["min_clearance_m"], cl, strict) is expected
    assert succeeded(True, -1e-3, cl, replace(settings, position_tol=1.0)) is False  # collides


def test_settings_no_push_can_use_are_refused():
    with pytest.raises(ProblemError, match="N >= 2"):
        push_items(2, 0, PushBatch(N=1))


@pytest.fixture(scope="module")
def ray_local():
    from toolkit.batch.ray_backend import start

    ray = start(workers=2)
    yield ray
    ray.shutdown()


def _pushes(ds: Dataset) -> dict:
    """Per id: (seed, success, plan status, face, goal) and the plan's arrays."""
    out = {}
    for i, rec in ds.records.items():
        plan = Plan.load(ds.path(i, "plan"))
        r = rec["result"]
        out[i] = ((rec["seed"], rec["success"], plan.status, r["face"], r["goal"]), plan.arrays)
    return out


def test_serial_process_and_ray_batches_give_the_same_pushes(tmp_path, ray_local):
    items = push_items(2, 5, SHORT)
    got = {}
    for backend in ("serial", "process", "ray"):
        res = run_batch(push_item, items, tmp_path / backend, batch_config(5, SHORT),
                        backend=backend, workers=2, progress=False)  # fmt: skip
        assert res["finished"] == 2 and res["failed"] == 0
        got[backend] = _pushes(Dataset(tmp_path / backend))
    assert (
        sorted(got["serial"])
        == sorted(got["process"])
        == sorted(got["ray"])
        == ["000000", "000001"]
    )
    for i, (head, arrays) in got["ray"].items():
        # workers run one thread each: process and Ray plans agree to the bit
        assert head == got["process"][i][0]
        assert all(np.array_equal(a, got["process"][i][1][k]) for k, a in arrays.items())
        # this driver may run multi-threaded linear algebra: the same plans up to round-off
        assert head == got["serial"][i][0]
        for k, a in arrays.items():
            np.testing.assert_allclose(got["serial"][i][1][k], a, rtol=1e-7, atol=1e-9)


def test_the_runner_writes_the_dataset_and_a_rerun_completes_it(tmp_path, capsys):
    out = tmp_path / "ds"
    args = ["--n", "1", "--seed", "5", "--backend", "serial", "--out", str(out), "--duration",
            "4", "--N", "40", "--half-size", "0.2", "--no-progress"]  # fmt: skip
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["finished"] == 1 and summary["ran"] == 1
    args[1] = "2"
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["ran"], summary["skipped"], summary["finished"]) == (1, 1, 2)
    ds = Dataset(out)
    for i, rec in ds.records.items():
        rep = ds.read_json(i, "report")
        assert rep["status"] == rec["result"]["plan_status"] == Plan.load(ds.path(i, "plan")).status
    assert "2 items:" in capsys.readouterr().out


def test_bad_input_is_one_error_line_and_exit_2(tmp_path, capsys):
    assert main(["--n", "0", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip().splitlines() == ["error: --n and --workers must be >= 1"]
    assert main(["--n", "1", "--ray-address", "x:1", "--out", str(tmp_path)]) == 2
    assert main(["--n", "1", "--N", "1", "--out", str(tmp_path / "a")]) == 2
    Dataset(tmp_path / "b", batch_config(0, SHORT))
    capsys.readouterr()
    assert main(["--n", "1", "--out", str(tmp_path / "b"), "--backend", "serial"]) == 2
    assert "other settings" in capsys.readouterr().err
