"""Statistics of a batch: success rate, time percentiles; and of Monte Carlo run summaries."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np

PERCENTILES = (50, 90, 99)


def percentiles(values, pcts: Sequence[float] = PERCENTILES) -> dict[str, float | None]:
    """``{"p50": ..., "p90": ..., "p99": ..., "max": ...}`` of the finite values (None if none)."""
    a = np.array([v for v in values if v is not None], float)
    a = a[np.isfinite(a)]
    out: dict[str, float | None] = {f"p{p:g}": (float(np.percentile(a, p)) if a.size else None)
                                    for p in pcts}  # fmt: skip
    out["max"] = float(a.max()) if a.size else None
    return out


def summary(records: Sequence[dict], total: int | None = None) -> dict:
    """Figures of a batch from its index records.

    Args:
        records: Index records (one per item: ``status``, ``success``, ``error``,
            ``solve_time_s``, ``time_s``).
        total: Items in the batch (default: the records); items without a record are
            counted as ``missing``.

    Returns:
        Dict with ``items, finished, done, failed, missing, succeeded, success_rate``
        (succeeded / items), ``solve_time_s`` and ``item_time_s`` (percentiles [s] over the
        finished items), ``time_per_item_s`` (mean worker time [s]) and ``errors`` (the most
        common failure messages with their counts).
    """
    total = len(records) if total is None else int(total)
    done = [r for r in records if r.get("status") == "done"]
    failed = [r for r in records if r.get("status") == "failed"]
    ok = sum(bool(r.get("success")) for r in records)
    times = [r.get("time_s") for r in records if r.get("time_s") is not None]
    common = Counter(str(r.get("error")).split(" (at ")[0] for r in failed).most_common(5)
    return {
        "items": total,
        "finished": len(records),
        "done": len(done),
        "failed": len(failed),
        "missing": total - len(records),
        "succeeded": int(ok),
        "success_rate": ok / total if total else None,
        "solve_time_s": percentiles(r.get("solve_time_s") for r in done),
        "item_time_s": percentiles(times),
        "time_per_item_s": float(np.mean(times)) if times else None,
        "errors": [{"error": e, "count": c} for e, c in common],
    }


def format_summary(s: dict) -> str:
    """Lines for a terminal: counts, success rate, time percentiles, throughput."""

    def ms(d: dict) -> str:
        return " ".join(f"{k} {v:.2f}" for k, v in d.items() if v is not None) or "-"

    rate = s["success_rate"]
    lines = [
        f"{s['items']} items: {s['succeeded']} succeeded ({rate:.1%}), {s['done']} done, "
        f"{s['failed']} failed, {s['missing']} missing"
        if rate is not None
        else "0 items",
        f"solve time [s]: {ms(s['solve_time_s'])}; item time [s]: {ms(s['item_time_s'])}",
    ]
    if "ran" in s:
        tput = s.get("throughput_items_per_s")
        lines.append(f"this run: {s['ran']} items in {s['wall_s']:.1f} s "
                     f"({tput or 0:.2f} items/s), {s['skipped']} already in the index")  # fmt: skip
    lines += [f"  {e['count']} x {e['error']}" for e in s["errors"]]
    return "\n".join(lines)


def summarize(records: Sequence[dict], params: Sequence[str]) -> dict:
    """Statistics of estimation runs at one setting (unsolved runs count, and apart).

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
