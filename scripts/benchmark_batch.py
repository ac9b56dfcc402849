"""Batch benchmark: 1 vs 2 workers (process, Ray), Ray's overhead, SIGKILL half way and re-run.

Throughput with 1 and 2 workers for the process pool and Ray, Ray's per-item overhead, and a
driver killed with SIGKILL half way then re-run (nothing lost, nothing done twice).
Workload: random pushes of `scripts/batch_pushing.py` (open loop, the default settings).
Throughput is counted from the index's finish times after the first W items (the start-up
of the workers left out) and also over the whole run. Per-item overhead = W / (steady
throughput) minus the mean time the function took inside its worker.
Picked up by scripts/benchmark.py (section "batch", a few minutes); alone it writes
out/benchmark_batch.json and the page docs/benchmarks/batch.md.

Usage: python scripts/benchmark_batch.py [--n 16] [--n-kill 16] [--seed 0]
       python scripts/benchmark_batch.py --n 200   # the 200-push overhead figures
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from tasks.pushing.batch import PushBatch, batch_config, push_item, push_items
from toolkit.batch import Dataset, run_batch
from toolkit.fileio import write_json
from toolkit.plan import Plan
from toolkit.provenance import machine, markdown_table, write_page

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "benchmarks" / "batch.md"


def timed_batch(backend: str, workers: int, n: int, seed: int, tmp: Path) -> dict:
    """One batch of n pushes in a fresh folder: wall time, throughputs, per-item overhead."""
    out = tmp / f"{backend}_{workers}"
    shutil.rmtree(out, ignore_errors=True)
    settings = PushBatch()
    items = push_items(n, seed, settings)
    res = run_batch(push_item, items, str(out), batch_config(seed, settings), backend=backend,
                    workers=workers, progress=False)  # fmt: skip
    recs = list(Dataset(out).records.values())
    ends = np.sort([r["finished_unix"] for r in recs])
    steady = (n - workers) / (ends[-1] - ends[workers - 1]) if n > workers else None
    mean_fn = float(np.mean([r["time_s"] for r in recs if r["time_s"] is not None]))
    per_item = workers / steady if steady else workers * res["wall_s"] / n
    return {"backend": backend, "workers": workers, "n": n, "wall_s": res["wall_s"],
            "throughput_items_per_s": res["throughput_items_per_s"],
            "steady_throughput_items_per_s": steady, "time_per_item_s": per_item,
            "function_time_per_item_s": mean_fn, "overhead_per_item_s": per_item - mean_fn,
            "failed": res["failed"], "succeeded": res["succeeded"]}  # fmt: skip


def scaling(n: int, seed: int, tmp: Path) -> dict:
    """Process and Ray, 1 and 2 workers, the same n pushes; speed-ups and Ray's overhead."""
    from toolkit.batch.ray_backend import start

    ray = start(workers=2)
    rows = {}
    try:
        for backend in ("process", "ray"):
            for w in (1, 2):
                row = timed_batch(backend, w, n, seed, tmp)
                rows[f"{backend}_{w}"] = row
                print(f"  {backend:7s} W={w}: {row['wall_s']:6.1f} s, "
                      f"{row['steady_throughput_items_per_s']:.3f} items/s steady, overhead "
                      f"{row['overhead_per_item_s'] * 1e3:6.1f} ms/item", flush=True)  # fmt: skip
    finally:
        ray.shutdown()
    out = {"rows": rows}
    for b in ("process", "ray"):
        one, two = rows[f"{b}_1"], rows[f"{b}_2"]
        out[f"{b}_speedup_2_vs_1"] = (
            two["steady_throughput_items_per_s"] / one["steady_throughput_items_per_s"]
        )
        out[f"{b}_speedup_2_vs_1_whole_run"] = one["wall_s"] / two["wall_s"]
    p2, r2 = rows["process_2"], rows["ray_2"]
    out["ray_overhead_vs_process_time_per_item"] = r2["overhead_per_item_s"] / p2["time_per_item_s"]
    out["ray_time_per_item_vs_process"] = r2["time_per_item_s"] / p2["time_per_item_s"] - 1.0
    return out


def _lines(index: Path) -> list[dict]:
    if not index.exists():
        return []
    return [json.loads(s) for s in index.read_text().splitlines() if s.endswith("}")]


def kill_and_resume(n: int, seed: int, tmp: Path, backend: str = "process") -> dict:
    """Run the batch script, SIGKILL it once half the pushes are in, re-run it; check the set."""
    out = tmp / f"kill_{backend}"
    shutil.rmtree(out, ignore_errors=True)
    cmd = [sys.executable, str(ROOT / "scripts" / "batch_pushing.py"), "--n", str(n),
           "--seed", str(seed), "--backend", backend, "--workers", "2", "--out", str(out),
           "--no-progress"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, start_new_session=True)
    index = out / "index.jsonl"
    while proc.poll() is None and len(_lines(index)) < n // 2:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {r["id"]: r["finished_unix"] for r in _lines(index)}
    t0 = time.perf_counter()
    subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL, timeout=3600)
    rerun_s = time.perf_counter() - t0
    lines = _lines(index)
    ids = [r["id"] for r in lines]
    ds = Dataset(out)
    readable = 0
    for i in ds.records:
        Plan.load(ds.path(i, "plan"))
        ds.read_json(i, "report")
        readable += 1
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # orphaned workers, if any are left
    except ProcessLookupError:
        pass
    return {"backend": backend, "n": n, "in_index_at_kill": len(before),
            "index_lines": len(lines), "distinct_items": len(set(ids)),
            "recomputed": sum(1 for r in lines if r["id"] in before
                              and r["finished_unix"] != before[r["id"]]),
            "files_readable": readable, "corrupt": len(ds.verify()), "rerun_s": rerun_s,
            "ok": len(lines) == len(set(ids)) == n and readable == n}  # fmt: skip


def run(n: int = 16, n_kill: int = 16, seed: int = 0) -> dict:
    """The batch section of the benchmark (a few minutes on 2 shared cores by default)."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="benchmark_batch_") as d:
        tmp = Path(d)
        res = {"scaling": scaling(n, seed, tmp)}
        s = res["scaling"]
        over = s["ray_overhead_vs_process_time_per_item"]
        print(f"  speed-up 2 vs 1 worker: process {s['process_speedup_2_vs_1']:.2f}x, ray "
              f"{s['ray_speedup_2_vs_1']:.2f}x; Ray overhead {over:.1%} of the process pool's "
              f"time per item")  # fmt: skip
        res["kill_resume"] = k = kill_and_resume(n_kill, seed + 1, tmp)
        print(f"  SIGKILL at {k['in_index_at_kill']}/{n_kill}: re-run -> {k['distinct_items']} "
              f"distinct items in {k['index_lines']} lines, {k['recomputed']} recomputed, "
              f"{k['files_readable']} readable, ok={k['ok']}")  # fmt: skip
    res["wall_s"] = time.perf_counter() - t0
    return res


def page_sections(res: dict) -> list[tuple[str, str]]:
    """The page: the scaling rows, the speed-ups and Ray's overhead, the SIGKILL run."""
    s = res["scaling"]
    head = ("backend", "workers", "pushes", "wall [s]", "throughput [items/s]",
            "steady throughput [items/s]", "time per item [s]", "function time per item [s]",
            "overhead per item [ms]", "failed")  # fmt: skip
    rows = [(r["backend"], r["workers"], r["n"], f"{r['wall_s']:.1f}",
             f"{r['throughput_items_per_s']:.3f}",
             "-" if r["steady_throughput_items_per_s"] is None
             else f"{r['steady_throughput_items_per_s']:.3f}",
             f"{r['time_per_item_s']:.2f}", f"{r['function_time_per_item_s']:.2f}",
             f"{1e3 * r['overhead_per_item_s']:.0f}", r["failed"])
            for r in s["rows"].values()]  # fmt: skip
    text = (
        "Random open-loop pushes of `scripts/batch_pushing.py` (default settings); steady "
        "throughput counted after the first W items.\n\n" + markdown_table(head, rows) + "\n\n"
        f"Speed-up 2 vs 1 worker (steady): process {s['process_speedup_2_vs_1']:.2f}×, Ray "
        f"{s['ray_speedup_2_vs_1']:.2f}× (whole run: {s['process_speedup_2_vs_1_whole_run']:.2f}× "
        f"/ {s['ray_speedup_2_vs_1_whole_run']:.2f}×). Ray's overhead per item: "
        f"{s['ray_overhead_vs_process_time_per_item']:.1%} of the process pool's time per item."
    )
    k = res["kill_resume"]
    kill = (
        f"`scripts/batch_pushing.py --n {k['n']} --backend {k['backend']} --workers 2`, killed "
        f"with SIGKILL once {k['in_index_at_kill']} pushes were in the index, then run again "
        f"({k['rerun_s']:.1f} s): {k['index_lines']} index lines, {k['distinct_items']} distinct "
        f"items, {k['recomputed']} recomputed, {k['files_readable']} readable, "
        f"{k['corrupt']} corrupt; {'nothing lost, nothing done twice' if k['ok'] else 'FAILED'}."
    )
    return [("Scaling: process pool and Ray", text), ("SIGKILL half way, then re-run", kill)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=16, help="pushes per scaling run")
    ap.add_argument("--n-kill", type=int, default=16, help="pushes of the SIGKILL run")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "benchmark_batch.json")
    ap.add_argument("--page", type=Path, default=PAGE, help="Markdown page of the figures")
    ap.add_argument("--no-page", action="store_true", help="do not write the page")
    args = ap.parse_args(argv)
    started = machine()
    result = run(args.n, args.n_kill, args.seed)
    write_json(args.out, result)
    if not args.no_page:
        title = "Batches: process pool, Ray, kill and resume"
        write_page(args.page, title, argv, page_sections(result),
                   program="python scripts/benchmark_batch.py", started=started)  # fmt: skip
    print(f"wrote {args.out} in {result['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
