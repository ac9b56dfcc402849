"""The batch runner: items with ids and seeds, results streamed into a resumable dataset."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from toolkit.batch.backends import Done, check_backend, execute
from toolkit.batch.dataset import Dataset, DatasetError
from toolkit.batch.summary import summary


@dataclass(frozen=True)
class Item:
    """One unit of work.

    Attributes:
        id: Unique name within its batch (the stem of its files).
        seed: Seed of the item's own random generator (its result depends on it alone).
        params: JSON-ready settings shared by the batch or specific to the item.
    """

    id: str
    seed: int
    params: dict = field(default_factory=dict)


@dataclass
class Outcome:
    """What an item's function returns to the runner.

    Attributes:
        success: The item met its goal (a solved and validated plan, a converged fit).
        record: Small JSON-ready figures copied into the index line (under "result").
        files: name -> an object with ``save(path)`` (``.npz``) or JSON-ready data (``.json``).
        solve_time_s: The item's solver time [s] (None: not applicable).
    """

    success: bool
    record: dict = field(default_factory=dict)
    files: dict = field(default_factory=dict)
    solve_time_s: float | None = None


def run_seeds(seed: int | Sequence[int], n: int) -> list[int]:
    """``n`` independent item seeds from a master seed (an int or a list of ints).

    More items extend the list without reshuffling it (``run_seeds(s, 3) == run_seeds(s, 5)[:3]``).
    """
    entropy = [int(s) for s in seed] if isinstance(seed, (list, tuple)) else int(seed)
    return [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(entropy).spawn(int(n))]


def make_items(n: int, seed: int | Sequence[int], params: dict | None = None) -> list[Item]:
    """``n`` items ``"000000", "000001", ...`` with seeds from :func:`run_seeds`."""
    width = max(6, len(str(max(n - 1, 0))))
    return [Item(f"{i:0{width}d}", s, dict(params or {})) for i, s in enumerate(run_seeds(seed, n))]


def _bar(total: int, enabled: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, desc=desc, unit="item", dynamic_ncols=True)


def _record(item: Item, done: Done, dataset: Dataset) -> dict:
    """The index line of a finished item (its files written first)."""
    rec = {"id": item.id, "seed": item.seed, "status": "failed", "success": False,
           "error": done.error, "solve_time_s": None, "time_s": done.time_s, "files": {},
           "sha256": {}, "result": {}, "finished_unix": time.time()}  # fmt: skip
    if not done.ok:
        return rec
    out = done.value
    if not isinstance(out, Outcome):
        rec["error"] = f"the item function returned {type(out).__name__}, not an Outcome"
        return rec
    try:
        rec["files"], rec["sha256"] = dataset.write_files(item.id, out.files)
    except Exception as exc:  # noqa: BLE001 - an unwritable result fails its item only
        rec["error"] = f"writing the files failed: {type(exc).__name__}: {exc}"
        return rec
    rec.update(status="done", success=bool(out.success), solve_time_s=out.solve_time_s,
               result=out.record)  # fmt: skip
    return rec


def run_batch(
    fn: Callable[[Item], Outcome],
    items: Sequence[Item],
    out: str,
    config: dict | None = None,
    backend: str = "process",
    workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
    desc: str = "items",
    retry_failed: bool = False,
    repair: bool = False,
    stop_after: int | None = None,
) -> dict:
    """Run ``fn`` over the items not yet in the dataset at ``out``, streaming each result in.

    Each finished item's files are written atomically, then its line is appended (fsync'd) to
    ``out/index.jsonl``. Items already in the index are skipped, so a re-run after an
    interruption (even SIGKILL) completes the set, every item exactly once. An item whose
    function raises, or whose worker dies, is recorded with status "failed" and its error.

    Args:
        fn: Module-level function of an :class:`Item` returning an :class:`Outcome`.
        items: The items (unique ids).
        out: The dataset folder.
        config: JSON-ready settings of the batch (checked against an existing folder).
        backend: "serial", "process" or "ray" (see :func:`toolkit.batch.backends.execute`).
        workers: Parallel workers.
        ray_address: Address of a running Ray cluster (None: a local instance).
        progress: Show a tqdm progress bar.
        desc: Label of the progress bar.
        retry_failed: Run again the items recorded as failed.
        repair: Run again the items whose files are missing or corrupt (else an error).
        stop_after: Stop once this many items finished in this run (tests, benchmarks).

    Returns:
        :func:`toolkit.batch.summary.summary` of the whole dataset, with ``ran`` (items run
        now), ``skipped``, ``wall_s`` and ``throughput_items_per_s`` of this run.

    Raises:
        DatasetError: Duplicate ids, other settings in the folder, or corrupt files (named)
            without ``repair``.
        SolverOptionError: An unknown backend.
    """
    check_backend(backend)
    items = list(items)
    ids = [it.id for it in items]
    if len(set(ids)) != len(ids):
        raise DatasetError("item ids must be unique")
    ds = Dataset(out, config)
    todo = _todo(ds, items, retry_failed, repair)
    t0 = time.perf_counter()
    ran = 0
    stream = execute(fn, todo, backend, workers, ray_address)
    bar = _bar(len(todo), progress, desc)
    try:
        for done in stream:
            rec = _record(todo[done.key], done, ds)
            ds.append(rec)
            ran += 1
            bar.update(1)
            if rec["status"] == "failed":
                bar.write(f"{rec['id']}: failed: {rec['error']}")
            if stop_after is not None and ran >= stop_after:
                break
    finally:
        getattr(stream, "close", lambda: None)()
        bar.close()
    wall = time.perf_counter() - t0
    res = summary([ds.records[i] for i in ids if i in ds.records], total=len(items))
    tput = ran / wall if wall > 0 else None
    res.update(ran=ran, skipped=len(items) - len(todo), wall_s=wall,
               throughput_items_per_s=tput, out=str(ds.root))  # fmt: skip
    return res


def _todo(ds: Dataset, items: list[Item], retry_failed: bool, repair: bool) -> list[Item]:
    """The items to run: not in the index, failed (if retried), or with corrupt files (repair).

    Raises:
        DatasetError: Corrupt or missing files, named, without ``repair``.
    """
    bad = ds.verify([it.id for it in items if it.id in ds.records])
    if bad and not repair:
        lines = [line for v in bad.values() for line in v]
        msg = "; ".join(lines[:10])
        raise DatasetError(
            f"{len(lines)} dataset file(s) missing or corrupt: {msg} (repair runs them again)"
        )

    def needed(it: Item) -> bool:
        rec = ds.records.get(it.id)
        if rec is None or it.id in bad:
            return True
        return retry_failed and rec.get("status") == "failed"

    return [it for it in items if needed(it)]


def run_parallel(
    fn: Callable,
    items: Sequence,
    backend: str = "process",
    workers: int | None = None,
    progress: bool = True,
    desc: str = "runs",
    on_failure: Callable[[Any, str], Any] | None = None,
    ray_address: str | None = None,
) -> list:
    """Apply ``fn`` to every item and return the results in the order of ``items`` (in memory).

    The same backends as :func:`run_batch`; results depend only on the items, not on the
    schedule. A failed item (the function raised or its worker died) is replaced by
    ``on_failure(item, error)``, or raises :class:`toolkit.errors.SolverError` without it.

    Raises:
        SolverOptionError: An unknown backend, or "ray" without Ray installed.
        SolverError: A failed item without ``on_failure``.
    """
    from toolkit.errors import SolverError

    items = list(items)
    out: list = [None] * len(items)
    stream = execute(fn, items, backend, workers, ray_address)
    bar = _bar(len(items), progress, desc)
    try:
        for done in stream:
            if done.ok:
                out[done.key] = done.value
            elif on_failure is None:
                raise SolverError(f"item {done.key} failed: {done.error}")
            else:
                out[done.key] = on_failure(items[done.key], done.error)
            bar.update(1)
    finally:
        bar.close()
    return out
