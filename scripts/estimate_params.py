"""Monte Carlo of soft-wall cart-pole parameter estimation (mc, mp, k) against noise level.

For each noise level, runs with true parameters drawn from TRUE_RANGE and fresh input signals;
data from the planner's own implicit-Euler model and from MuJoCo (MJCF walls matched to k).
Writes out/estimation/results.json and out/estimation/estimation_boxplots.png.

Example:
    python scripts/estimate_params.py --runs 20 --seed 0
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tasks.cartpole.estimation import BOUNDS, TRUE_RANGE, monte_carlo  # noqa: E402
from tasks.cartpole.walls_data import ESTIMATED  # noqa: E402
from toolkit.batch import BACKENDS, summarize  # noqa: E402
from toolkit.fileio import (
    atomic_write,  # noqa: E402
    write_json,  # noqa: E402
)

SIGMAS = (1e-4, 1e-3, 1e-2, 5e-2)


def parse(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--runs", type=int, default=20, help="runs per noise level (model data)")
    ap.add_argument("--mujoco-runs", type=int, default=None, help="runs per level, MuJoCo data")
    ap.add_argument("--sigmas", type=float, nargs="+", default=list(SIGMAS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--backend", choices=BACKENDS, default="process")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--experiments", type=int, default=2, help="experiments per run")
    ap.add_argument("--samples", type=int, default=151, help="samples per experiment")
    ap.add_argument("--dt", type=float, default=0.02, help="sampling step [s]")
    ap.add_argument("--mujoco-scheme", default="midpoint", choices=("midpoint", "implicit_euler"))
    ap.add_argument("--mujoco-substeps", type=int, default=2)
    ap.add_argument("--no-mujoco", action="store_true")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--out", default="out/estimation")
    return ap.parse_args(argv)


def levels(records, sigmas):
    out = []
    for s in sigmas:
        recs = [r for r in records if r["sigma"] == s]
        out.append({"sigma": s, **summarize(recs, ESTIMATED)})
    return out


def plot(path: Path, model, mujoco, sigmas) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("nRMSE", lambda r: r["nrmse"])] + [
        (f"relative error {p}", lambda r, p=p: r["rel_error"][p]) for p in ESTIMATED
    ]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.8))
    for ax, (title, get) in zip(axes, panels, strict=True):
        for recs, off, color, label in ((model, -0.18, "C0", "model data"),
                                        (mujoco, 0.18, "C1", "MuJoCo data")):  # fmt: skip
            if not recs:
                continue
            data = [[max(get(r), 1e-12) for r in recs if r["sigma"] == s and r["solved"]]
                    for s in sigmas]  # fmt: skip
            pos = np.arange(len(sigmas)) + off
            bp = ax.boxplot(data, positions=pos, widths=0.3, patch_artist=True, showfliers=True)
            for box in bp["boxes"]:
                box.set_facecolor(color)
                box.set_alpha(0.6)
            ax.plot([], [], color=color, lw=6, alpha=0.6, label=label)
        if title == "nRMSE":
            floor = [np.median([r["nrmse_noise_floor"] for r in model if r["sigma"] == s])
                     for s in sigmas]  # fmt: skip
            ax.plot(np.arange(len(sigmas)), floor, "k_", ms=22, mew=2, label="noise floor")
        ax.set_yscale("log")
        ax.set_xticks(np.arange(len(sigmas)), [f"{s:g}" for s in sigmas])
        ax.set_xlabel("noise σ")
        ax.set_title(title)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, dpi=120, format="png"))
    plt.close(fig)


def main(argv=None) -> int:
    args = parse(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    common = dict(n_experiments=args.experiments, n_samples=args.samples, dt=args.dt)
    run_kw = dict(backend=args.backend, workers=args.workers, seed=args.seed)
    t0 = time.perf_counter()
    model = monte_carlo(args.sigmas, args.runs, source="model", **run_kw, **common)
    t_model = time.perf_counter() - t0
    mujoco = []
    if not args.no_mujoco:
        n = args.runs if args.mujoco_runs is None else args.mujoco_runs
        mj = dict(scheme=args.mujoco_scheme, substeps=args.mujoco_substeps)
        mujoco = monte_carlo(args.sigmas, n, source="mujoco", **run_kw, **common, **mj)
    t_all = time.perf_counter() - t0
    result = {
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
    write_json(out / "results.json", result)
    if not args.no_plot:
        plot(out / "estimation_boxplots.png", model, mujoco, args.sigmas)
    print(f"{len(model)} model runs in {t_model:.1f} s, {len(mujoco)} MuJoCo runs, "
          f"total {t_all:.1f} s")  # fmt: skip
    for name, rows in (("model", result["by_sigma"]), ("mujoco", result["mujoco"])):
        for row in rows:
            errs = " ".join(f"{p} {row['rel_error_median'][p]:.2e}" for p in ESTIMATED)
            ratio = row["nrmse_to_floor_median"]
            print(f"{name:6s} σ={row['sigma']:<7g} solved {row['solved']}/{row['runs']} "
                  f"nRMSE {row['nrmse_median']:.2e} (p90 {row['nrmse_p90']:.2e}, "
                  f"/floor {ratio:.3f}) median rel err: {errs}")  # fmt: skip
    print(f"wrote {out / 'results.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
