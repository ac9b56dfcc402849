"""plots.png of a reach: a top view of the arm and the boxes first, then the time series."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from tasks.reach.model import ReachModel
from tasks.reach.scenarios import Scenario
from toolkit.plan import Plan
from toolkit.sim.torque_replay import TorqueRollout

POSES = 6
"""Arm poses drawn along the plan in the top view (start and end included)."""


def _box_corners(center: np.ndarray, yaw: float, half: np.ndarray) -> np.ndarray:
    """Corners (4, 2) [m] of a box of half extents ``half`` turned by ``yaw`` [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s], [s, c]])
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.asarray(half)[:2]
    return np.asarray(center)[:2] + local @ R.T


def draw_top_view(ax, scenario: Scenario, model: ReachModel, plan: Plan,
                  ro: TorqueRollout | None) -> None:  # fmt: skip
    """Boxes, the arm's links at a few plan times, the planned and MuJoCo end-effector paths."""
    for k, (name, (c, yaw, half)) in enumerate(model.boxes.items()):
        ax.add_patch(Polygon(_box_corners(c, yaw, half), closed=True, color="0.45", zorder=2,
                             label="boxes" if k == 0 else None))  # fmt: skip
        top = _box_corners(c, yaw, half)[:, 1].max()
        ax.annotate(name, (float(c[0]), float(top) + 0.01), ha="center", va="bottom",
                    fontsize=7, color="0.25")  # fmt: skip
    q = plan.x("q")
    t = plan.t()
    cmap = colormaps["viridis"]
    for i, k in enumerate(np.linspace(0, len(q) - 1, POSES).round().astype(int)):
        col = cmap(i / (POSES - 1))
        for j, ((a, b), lk) in enumerate(zip(model.segments(q[k]), model.links, strict=True)):
            ax.plot([a[0], b[0]], [a[1], b[1]], color=col, lw=2.2 * lk.radius / 0.02 + 1,
                    solid_capstyle="round", alpha=0.85, zorder=3,
                    label=f"arm at t = {t[k]:.2f} s" if j == 0 else None)  # fmt: skip
    ee = np.array([model.ee_xy(qk) for qk in q])
    ax.plot(ee[:, 0], ee[:, 1], color="tab:blue", lw=1.5, ls="--", label="plan: end effector")
    if ro is not None:
        ee_mj = np.array([model.ee_xy(qk) for qk in ro.qpos[::10]])
        ax.plot(ee_mj[:, 0], ee_mj[:, 1], color="tab:orange", lw=1.2,
                label="MuJoCo replay: end effector")  # fmt: skip
    start = model.ee_xy(scenario.q_start)
    ax.plot(*start, "ks", ms=7, label="start A")
    ax.add_patch(Circle(scenario.goal, 0.01, fill=False, ec="tab:green", lw=2, zorder=5))
    ax.plot(*scenario.goal, "+", color="tab:green", ms=10, label="goal B")
    ax.plot(0, 0, "k^", ms=8, label="arm base")
    ax.set_aspect("equal")
    ax.set(xlabel="x [m]", ylabel="y [m]", title="top view (links at their capsule cores)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.01, 0.5))


def _series(model: ReachModel, plan: Plan, ro: TorqueRollout | None) -> dict:
    """Panels: joints, torques (plan and MuJoCo), planned clearances, MuJoCo distances."""
    t = plan.t()
    joints = [f"joint {k + 1}" for k in range(plan.x("q").shape[1])]
    q = {f"plan: {j}": (t, plan.x("q")[:, k]) for k, j in enumerate(joints)}
    tau = {f"plan: {j}": (t[1:], plan.u("tau")[:, k]) for k, j in enumerate(joints)}
    if ro is not None:
        q |= {f"MuJoCo: {j}": (ro.t, ro.qpos[:, k]) for k, j in enumerate(joints)}
        tau |= {f"MuJoCo (ff + PD): {j}": (ro.t, ro.tau[:, k]) for k, j in enumerate(joints)}
    clear = np.array([model.clearances(qk) for qk in plan.x("q")])
    names = [f"{lk.name} to {ob}" for lk in model.links for ob in model.boxes]
    series = {
        "joint angle [rad]": q,
        "joint torque [N m]": tau,
        "planned clearance [m]": {n: (t, clear[:, k]) for k, n in enumerate(names)},
    }
    if ro is not None:
        series["MuJoCo distance [m]"] = {key.replace("|", " to "): (ro.t, d)
                                         for key, d in ro.pair_distance.items()}  # fmt: skip
    return series


def reach_figure(scenario: Scenario, model: ReachModel, plan: Plan,
                 ro: TorqueRollout | None, title: str = "") -> Figure:  # fmt: skip
    """The figure of a reach: top view, then the time-series panels (two columns)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from toolkit.viz.plots import draw_panel

    series = _series(model, plan, ro)
    hom = plan.stats.get("homotopy_log") or []
    residuals = len(hom) > 1 and bool(plan.stats.get("homotopy_steps"))
    rows = int(np.ceil((len(series) + residuals) / 2))
    fig = Figure(figsize=(12, 5.0 + 3.0 * rows))
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(1 + rows, 2, height_ratios=[5.0 / 3.0] + [1] * rows)
    draw_top_view(fig.add_subplot(grid[0, :]), scenario, model, plan, ro)
    colors = {}
    for k, j in enumerate(f"joint {i + 1}" for i in range(plan.x("q").shape[1])):
        for who in ("plan", "MuJoCo", "MuJoCo (ff + PD)"):
            colors[f"{who}: {j}"] = f"C{k}"
    for k, (name, panel) in enumerate(series.items()):
        ax = fig.add_subplot(grid[1 + k // 2, k % 2])
        draw_panel(ax, name, panel, colors=colors, step=name.startswith("joint torque"))
        ax.set_xlabel("t [s]")
        ax.legend(fontsize="x-small", ncol=2)
    if residuals:  # a homotopy over complementarity pairs: its residuals
        from toolkit.viz.plots import plot_residuals

        k = len(series)
        plot_residuals(fig.add_subplot(grid[1 + k // 2, k % 2]),
                       [h.get("residual", np.nan) for h in hom], [h["delta"] for h in hom],
                       1e-6)  # fmt: skip
    if title:
        fig.suptitle(title, fontweight="bold")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.97))
    return fig


def write_plots(path: Path, scenario: Scenario, model: ReachModel, plan: Plan,
                ro: TorqueRollout | None, title: str = "") -> Path:  # fmt: skip
    """Write :func:`reach_figure` to a PNG (atomically) and return its path."""
    from toolkit.viz.plots import save_figure

    return save_figure(reach_figure(scenario, model, plan, ro, title), path)
