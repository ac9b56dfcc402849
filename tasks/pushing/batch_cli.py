"""Plan and validate N random pushes into a resumable dataset folder (serial, processes or Ray).

Usage: python scripts/batch_pushing.py --n 1000 --seed 0 --workers 2 --out out/batch/pushing
Each push is drawn from its own seed (goals and obstacles as the pushing benchmark draws
them), planned, and validated in MuJoCo open loop (or in closed loop with --closed-loop).
Writes DIR/plan/<id>.npz, DIR/report/<id>.json, DIR/index.jsonl (a line per finished push),
DIR/batch.json (the settings) and DIR/summary.json. Running the same command again skips the
pushes already in the index and completes the rest (also after the run was killed).
With --backend ray and no --ray-address a local Ray instance on 127.0.0.1 is started;
--ray-address HOST:PORT (or ray://HOST:10001) sends the pushes to a running cluster.
Exit status: 0 when every push finished (solved or not), 1 when some failed, 2 for bad input
(one ``error: ...`` line on stderr; --debug shows the traceback).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from tasks.pushing.batch import PushBatch, batch_config, push_item, push_items
from toolkit.batch import BACKENDS, Dataset, format_summary, run_batch
from toolkit.cli import ArgParser, add_common_flags, check_out, files_line, print_result, run_main
from toolkit.fileio import write_json


def parse(argv=None) -> argparse.Namespace:
    """The command line of batch_pushing (the module docstring is its help)."""
    ap = ArgParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--n", type=int, default=100, help="number of pushes")
    ap.add_argument("--seed", type=int, default=0, help="master seed of the push seeds")
    ap.add_argument("--backend", choices=BACKENDS, default="process")
    ap.add_argument("--workers", type=int, default=None, help="parallel workers (default: cores)")
    ap.add_argument("--ray-address", default=None, help="a running Ray cluster (HOST:PORT)")
    ap.add_argument("--closed-loop", action="store_true", help="validate in closed loop")
    ap.add_argument("--obstacles", type=int, default=2, help="obstacles per push")
    ap.add_argument("--half-size", type=float, default=0.3,
                    help="goals and obstacles in a square of this half side [m]")  # fmt: skip
    ap.add_argument("--duration", type=float, default=10.0, help="push duration [s]")
    ap.add_argument("--N", type=int, default=100, help="grid intervals per plan")
    ap.add_argument("--retry-failed", action="store_true", help="run failed pushes again")
    ap.add_argument("--repair", action="store_true", help="redo pushes with corrupt files")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_common_flags(ap, "out/batch/pushing", html=False, out_default=Path("out/batch/pushing"))
    return ap.parse_args(argv)


def check(args: argparse.Namespace) -> None:
    """Refuse settings no batch can use.

    Raises:
        ToolkitError: naming the setting.
    """
    from toolkit.errors import DataError

    if args.n < 1 or (args.workers is not None and args.workers < 1):
        raise DataError("--n and --workers must be >= 1")
    if args.ray_address and args.backend != "ray":
        raise DataError("--ray-address needs --backend ray")


def task_figures(ds: Dataset, ids: list[str]) -> dict:
    """Medians of the final errors over the batch's finished, validated pushes [m, rad]."""
    out = {}
    recs = [ds.records[i]["result"] for i in ids if ds.records.get(i, {}).get("status") == "done"]
    for key in ("open_loop_position_error_m", "open_loop_heading_error_rad",
                "closed_loop_position_error_m", "closed_loop_heading_error_rad"):  # fmt: skip
        vals = [r[key] for r in recs if r.get(key) is not None]
        if vals:
            out[f"median_{key}"] = float(np.median(vals))
    out["solved"] = sum(bool(r.get("solved")) for r in recs)
    return out


def _run(argv: list[str]) -> int:
    args = parse(argv)
    check(args)
    check_out(args.out)
    a = args
    settings = PushBatch(a.closed_loop, a.half_size, a.obstacles, a.duration, a.N)
    items = push_items(args.n, args.seed, settings)
    res = run_batch(push_item, items, str(args.out), batch_config(args.seed, settings),
                    backend=args.backend, workers=args.workers, ray_address=args.ray_address,
                    progress=not args.no_progress, desc="pushes",
                    retry_failed=args.retry_failed, repair=args.repair)  # fmt: skip
    res["pushing"] = task_figures(Dataset(args.out), [it.id for it in items])
    write_json(args.out / "summary.json", res)
    print(format_summary(res))
    figs = res["pushing"]
    print(f"solved plans: {figs['solved']}; " + ", ".join(
        f"{k[7:]} {v:.3g}" for k, v in figs.items() if k.startswith("median_")))  # fmt: skip
    print(files_line(args.out, ["batch.json", "index.jsonl", "plan/", "report/", "summary.json"]))
    if res["failed"]:
        return print_result(1, f"{res['failed']} of {res['items']} pushes failed (see the errors "
                            "above; --retry-failed runs them again)")  # fmt: skip
    return print_result(0, f"every push of {res['items']} finished, {figs['solved']} solved")


def main(argv=None) -> int:
    """Run the batch, write summary.json, print the summary; exit status (see the docstring)."""
    return run_main(_run, argv)
