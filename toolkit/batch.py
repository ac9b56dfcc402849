"""Monte Carlo runs in parallel (processes or Ray) with a progress bar, and their statistics."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

from toolkit.errors import SolverOptionError

BACKENDS = ("process", "serial", "ray")


def run_seeds(seed: int | Sequence[int], n: int) -> list[int]:
    """``n`` independent run seeds derived from a master seed (an int or a list of ints)."""
    entropy = [int(s) for s in seed] if isinstance(seed, (list, tuple)) else int(seed)
    return [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(entropy).spawn(int(n))]


def run_parallel(
    fn: Callable,
    items: Sequence,
    backend: str = "process",
    workers: int | None = None,
    progress: bool = True,
    desc: str = "runs",
) -> list:
    """Apply ``fn`` to every item, in parallel, returning results in the order of ``items``.

    Results depend only on the items (each run seeds its own generator), not on the schedule,
    so a run is deterministic for a seed whatever the backend or the number of workers.

    Args:
        fn: A picklable (module-level) function of one item.
        items: The run specifications.
        backend: "process" (``concurrent.futures`` over local cores), "serial" (this
            process) or "ray" (a Ray cluster if ``ray`` is installed; ``ray.init()`` is called
            when Ray is not initialised yet, which connects to ``RAY_ADDRESS`` if set).
        workers: Processes for "process" (default: the machine's cores).
        progress: Show a tqdm progress bar.
        desc: Label of the progress bar.

    Returns:
        The list of ``fn(item)``.

    Raises:
        SolverOptionError: for an unknown backend, or "ray" when Ray is not installed.
    """
    if backend not in BACKENDS:
        raise SolverOptionError(f"unknown backend {backend!r}; choose from {BACKENDS}")
    items = list(items)
    bar = _bar(len(items), progress, desc)
    out: list = [None] * len(items)
    try:
        if backend == "serial":
            for i, item in enumerate(items):
                out[i] = fn(item)
                bar.update(1)
        elif backend == "process":
            n = max(1, min(workers or os.cpu_count() or 1, len(items) or 1))
            with ProcessPoolExecutor(max_workers=n) as pool:
                futures = {pool.submit(fn, item): i for i, item in enumerate(items)}
                for fut in as_completed(futures):
                    out[futures[fut]] = fut.result()
                    bar.update(1)
        else:
            out = _run_ray(fn, items, bar)
    finally:
        bar.close()
    return out


def _run_ray(fn, items, bar) -> list:
    try:
        import ray
    except ImportError as exc:
        raise SolverOptionError(
            "backend 'ray' needs Ray: pip install 'ray[default]' (or use backend 'process')"
        ) from exc
    if not ray.is_initialized():
        ray.init(ignore_reinit_error=True)
    remote = ray.remote(fn)
    refs = [remote.remote(item) for item in items]
    index = {ref: i for i, ref in enumerate(refs)}
    out: list = [None] * len(items)
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        for ref in done:
            out[index[ref]] = ray.get(ref)
            bar.update(1)
    return out


def _bar(total: int, enabled: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, desc=desc, unit="run", dynamic_ncols=True)


def summarize(records: Sequence[dict], params: Sequence[str]) -> dict:
    """Statistics of runs at one setting (all runs count; unsolved ones are also counted apart).

    Args:
        records: Run summaries with "solved", "nrmse", "nrmse_noise_floor" and
            "rel_error" (param -> relative error).
        params: Parameter names.

    Returns:
        Dict with ``runs, solved, nrmse_median, nrmse_p10, nrmse_p90, noise_floor_median,
        nrmse_to_floor_median`` (median of the per-run ratio nRMSE / noise-floor nRMSE; NaN
        without noise), ``rel_error_median``, ``rel_error_p10``, ``rel_error_p90`` and
        ``rel_error_max`` (param -> value).
    """
    nr = np.array([r["nrmse"] for r in records], float)
    floor = np.array([r["nrmse_noise_floor"] for r in records], float)
    ratio = np.where(floor > 0, nr / np.where(floor > 0, floor, 1.0), np.nan)
    rel = {p: np.array([r["rel_error"][p] for r in records], float) for p in params}

    def q(a, pct):
        return float(np.nanpercentile(a, pct)) if a.size and np.isfinite(a).any() else None

    return {
        "runs": len(records),
        "solved": int(sum(bool(r["solved"]) for r in records)),
        "nrmse_median": q(nr, 50),
        "nrmse_p10": q(nr, 10),
        "nrmse_p90": q(nr, 90),
        "noise_floor_median": q(floor, 50),
        "nrmse_to_floor_median": q(ratio, 50),
        "rel_error_median": {p: q(v, 50) for p, v in rel.items()},
        "rel_error_p10": {p: q(v, 10) for p, v in rel.items()},
        "rel_error_p90": {p: q(v, 90) for p, v in rel.items()},
        "rel_error_max": {
            p: (float(np.nanmax(v)) if np.isfinite(v).any() else None) for p, v in rel.items()
        },
    }
