"""Figures of the cart-pole estimation: box plots of nRMSE and parameter errors per noise level."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tasks.cartpole.walls_data import ESTIMATED


def estimation_boxplots(path: Path, model: list[dict], mujoco: list[dict], sigmas) -> None:
    """Write the PNG: nRMSE and the relative error of each parameter against noise σ.

    Args:
        path: PNG file (written atomically).
        model: run summaries on model data (``tasks.cartpole.estimation.run``).
        mujoco: run summaries on MuJoCo data (may be empty).
        sigmas: the noise levels, in plotting order.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from toolkit.viz.plots import save_figure

    panels = [("nRMSE [-]", lambda r: r["nrmse"])] + [
        (f"relative error of {p} [-]", lambda r, p=p: r["rel_error"][p]) for p in ESTIMATED
    ]
    fig = Figure(figsize=(4.2 * len(panels), 3.8))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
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
        ax.set_xlabel("noise σ [m, rad] (cart position, pole angle)")
        ax.set_title(title)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)  # no pyplot: the global backend and figure list stay untouched
