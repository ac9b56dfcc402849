"""Monte Carlo of soft-wall cart-pole parameter estimation (mc, mp, k) against noise level.

For each noise level, runs with true parameters drawn from TRUE_RANGE and fresh input signals;
data from the planner's own implicit-Euler model and from MuJoCo (MJCF walls matched to k).
Writes DIR/results.json and DIR/estimation_boxplots.png (DIR = out/estimation or --out).
Exit codes: 0 every run finished (solved or not, the summary says); 1 some run could not
finish (an error); 2 bad input (one ``error: ...`` line on stderr; --debug: traceback).

Example:
    python scripts/estimate_params.py --runs 20 --seed 0
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from tasks.cartpole.estimation import BOUNDS, TRUE_RANGE, monte_carlo
from tasks.cartpole.walls_data import ESTIMATED
from toolkit.batch import BACKENDS, summarize
from toolkit.cli import ArgParser, add_common_flags, check_out, files_line, print_result, run_main
from toolkit.errors import DataError
from toolkit.fileio import write_json
from toolkit.provenance import command_line, versions

SIGMAS = (1e-4, 1e-3, 1e-2, 5e-2)


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    """Command line of the runner (the module docstring is its help)."""
    ap = ArgParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--runs", type=int, default=20, help="runs per noise level (model data)")
    ap.add_argument("--mujoco-runs", type=int, default=None, help="runs per level, MuJoCo data")
    ap.add_argument("--sigmas", type=float, nargs="+", default=list(SIGMAS), metavar="SIGMA",
                    help="measurement noise levels (std of the cart position [m] and pole "
                    "angle [rad] samples)")  # fmt: skip
    ap.add_argument("--seed", type=int, default=0, help="master seed of the runs")
    ap.add_argument("--backend", choices=BACKENDS, default="process")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--ray-address", default=None, help="with --backend ray: a running cluster")
    ap.add_argument("--experiments", type=int, default=2, help="experiments per run")
    ap.add_argument("--samples", type=int, default=151, help="samples per experiment")
    ap.add_argument("--dt", type=float, default=0.02, help="sampling step [s]")
    ap.add_argument("--mujoco-scheme", default="midpoint", choices=("midpoint", "implicit_euler"))
    ap.add_argument("--mujoco-substeps", type=int, default=2, help="MuJoCo steps per sample")
    ap.add_argument("--no-mujoco", action="store_true", help="model data only")
    ap.add_argument("--no-plot", action="store_true", help="do not write the box plots")
    add_common_flags(ap, "out/estimation", html=False, out_default=Path("out/estimation"))
    return ap.parse_args(argv)


def check(args: argparse.Namespace) -> None:
    """Refuse settings no run can use.

    Raises:
        DataError: naming the bad setting.
    """
    if args.runs < 1 or (args.mujoco_runs is not None and args.mujoco_runs < 0):
        raise DataError("--runs must be >= 1 and --mujoco-runs >= 0")
    if args.experiments < 1 or args.samples < 3 or args.mujoco_substeps < 1:
        raise DataError("need --experiments >= 1, --samples >= 3 and --mujoco-substeps >= 1")
    if not args.dt > 0 or any(not s >= 0 for s in args.sigmas):
        raise DataError("--dt must be > 0 and every --sigmas value >= 0")
    if args.ray_address and args.backend != "ray":
        raise DataError("--ray-address needs --backend ray")


def levels(records: list[dict], sigmas) -> list[dict]:
    """Statistics of the runs per noise level (``toolkit.batch.summarize``)."""
    out = []
    for s in sigmas:
        recs = [r for r in records if r["sigma"] == s]
        out.append({"sigma": s, **summarize(recs, ESTIMATED)})
    return out


def run(args: argparse.Namespace) -> dict:
    """Both Monte Carlo campaigns; the ``results.json`` content."""
    common = dict(n_experiments=args.experiments, n_samples=args.samples, dt=args.dt)
    run_kw = dict(backend=args.backend, workers=args.workers, seed=args.seed,
                  ray_address=args.ray_address)  # fmt: skip
    t0 = time.perf_counter()
    model = monte_carlo(args.sigmas, args.runs, source="model", **run_kw, **common)
    t_model = time.perf_counter() - t0
    mujoco = []
    if not args.no_mujoco:
        n = args.runs if args.mujoco_runs is None else args.mujoco_runs
        mj = dict(scheme=args.mujoco_scheme, substeps=args.mujoco_substeps)
        mujoco = monte_carlo(args.sigmas, n, source="mujoco", **run_kw, **common, **mj)
    t_all = time.perf_counter() - t0
    return {
        "settings": {
            **vars(args),
            "true_range": TRUE_RANGE,
            "bounds": BOUNDS,
            "estimated": list(ESTIMATED),
        },  # fmt: skip
        "by_sigma": levels(model, args.sigmas),
        "mujoco": levels(mujoco, args.sigmas) if mujoco else [],
        "wall_time_s": {"model": t_model, "total": t_all},
        "runs": {"model": model, "mujoco": mujoco},
    }


def report(result: dict) -> None:
    """Print the summary lines."""
    model, mujoco = result["runs"]["model"], result["runs"]["mujoco"]
    t = result["wall_time_s"]
    print(f"{len(model)} model runs in {t['model']:.1f} s, {len(mujoco)} MuJoCo runs, "
          f"total {t['total']:.1f} s")  # fmt: skip
    for name, rows in (("model", result["by_sigma"]), ("mujoco", result["mujoco"])):
        for row in rows:
            errs = " ".join(f"{p} {row['rel_error_median'][p]:.2e}" for p in ESTIMATED)
            ratio = row["nrmse_to_floor_median"]
            print(f"{name:6s} σ={row['sigma']:<7g} solved {row['solved']}/{row['runs']} "
                  f"nRMSE {row['nrmse_median']:.2e} (p90 {row['nrmse_p90']:.2e}, "
                  f"/floor {ratio:.3f}) median rel err: {errs}")  # fmt: skip


def verdict(result: dict) -> tuple[int, str]:
    """0 when every run finished (solved or not), 1 when some could not; and the counts."""
    runs = result["runs"]["model"] + result["runs"]["mujoco"]
    solved = sum(bool(r.get("solved")) for r in runs)
    errors = sum(str(r.get("status", "")).startswith("error") for r in runs)
    counts = f"{len(runs)} runs, {solved} solved"
    if errors:
        return 1, f"{errors} of {counts} could not finish"
    return 0, f"{counts}, every run finished"


def _run(argv: list[str]) -> int:
    args = parse(argv)
    check(args)
    out = Path(args.out)
    check_out(out)
    started = time.perf_counter()
    result = run(args)
    result["command"] = command_line(argv, "estimate_params.py")
    result["versions"] = versions()
    result["settings"]["out"] = str(out)
    write_json(out / "results.json", result)
    files = ["results.json"]
    if not args.no_plot:
        from tasks.cartpole.outputs import estimation_boxplots

        estimation_boxplots(out / "estimation_boxplots.png", result["runs"]["model"],
                            result["runs"]["mujoco"], args.sigmas)  # fmt: skip
        files.append("estimation_boxplots.png")
    report(result)
    print(files_line(out, files, started))
    return print_result(*verdict(result))


def main(argv: list[str] | None = None) -> int:
    """Run, write ``results.json`` (and the box plots), print the summary; exit status."""
    return run_main(_run, argv)
