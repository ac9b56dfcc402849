"""plots.png of an arm push: the top view (slider, obstacles, base, reach) first, then series."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle, Wedge

from tasks.arm_pushing.clearance import all_pairs, distances
from tasks.arm_pushing.model import ArmPushingModel
from tasks.arm_pushing.path import joint_path
from tasks.arm_pushing.problem import push_task
from tasks.arm_pushing.scenarios import BEARING, REACH, Scenario
from tasks.arm_pushing.sim import ArmRollout
from tasks.pushing import pusher_reference
from toolkit.plan import Plan

TABLE_HALF = (2.0, 2.0)
"""Half sizes [m] of the table drawn under the top view (the arm's table is 4 m square)."""
FOOTPRINTS = 8
"""Slider footprints drawn along each run of the top view."""
COLORS = {"plan": (0.58, 0.40, 0.74), "open loop": (1.0, 0.5, 0.05),
          "closed loop": (0.17, 0.63, 0.17), "goal": (0.85, 0.65, 0.0)}  # fmt: skip
"""Colours of the runs (those of the point pusher's figure)."""
LABELS = {"plan": "plan", "open loop": "MuJoCo open loop", "closed loop": "MuJoCo closed loop"}


def _reach_region(ax) -> None:
    """The arm's base and the annular sector its goals may lie in (REACH x BEARING)."""
    lo, hi = REACH
    b0, b1 = np.degrees(BEARING)
    ax.add_patch(Wedge((0, 0), hi, b0, b1, width=hi - lo, fc=(0.2, 0.4, 0.9, 0.08),
                       ec=(0.2, 0.4, 0.9, 0.6), ls="--", lw=1.0, zorder=1,
                       label=f"goal region\n({lo}-{hi} m, {b0:.0f} to {b1:.0f} deg)"))  # fmt: skip
    ax.plot(0, 0, "k^", ms=9, zorder=6, label="arm base (its axis)")


def _footprint(pose, hx: float, hy: float) -> np.ndarray:
    """Corners (4, 2) [m] of the slider's footprint at a planar pose (x, y, theta)."""
    c, si = np.cos(pose[2]), np.sin(pose[2])
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return np.asarray(pose[:2]) + local @ np.array([[c, si], [-si, c]])


def _draw_run(ax, name: str, t, pose, tip, hx: float, hy: float) -> None:
    """One run: the slider's path, FOOTPRINTS footprints along it, the tool tip's path."""
    col = COLORS[name]
    ax.plot(pose[:, 0], pose[:, 1], color=col, lw=1.8, label=f"{LABELS[name]}: slider")
    ax.plot(tip[:, 0], tip[:, 1], color=col, lw=0.9, ls=":")
    for tk in np.linspace(t[0], t[-1], FOOTPRINTS + 1)[1:]:
        p = [np.interp(tk, t, pose[:, j]) for j in range(3)]
        ax.add_patch(Polygon(_footprint(p, hx, hy), closed=True, fill=False, ec=col, lw=0.9,
                             alpha=0.8, zorder=3))  # fmt: skip


def draw_top_view(ax, sc: Scenario, model: ArmPushingModel, plan: Plan,
                  runs: dict[str, ArmRollout]) -> None:  # fmt: skip
    """Table, obstacles, start and goal, slider footprints and tool tip paths, base and reach.

    Args:
        ax: The axes.
        sc: The scenario.
        model: Its model.
        plan: The joint plan.
        runs: MuJoCo run name ("open loop", "closed loop") -> its rollout.
    """
    hx, hy = model.params.half_x, model.params.half_y
    ref = pusher_reference(plan, push_task(sc), model.params)
    ax.add_patch(Rectangle((-TABLE_HALF[0], -TABLE_HALF[1]), 2 * TABLE_HALF[0],
                           2 * TABLE_HALF[1], color=(0.96, 0.93, 0.86), zorder=0))  # fmt: skip
    for k, (x, y, h, _) in enumerate(sc.absolute_obstacles()):
        ax.add_patch(Rectangle((x - h, y - h), 2 * h, 2 * h, color="0.35", zorder=2,
                               label="obstacles" if k == 0 else None))  # fmt: skip
    _draw_run(ax, "plan", ref.t, ref.slider_pose, ref.pusher_xy, hx, hy)
    for name, ro in runs.items():
        _draw_run(ax, name, ro.t, ro.slider_pose, ro.tip_xy, hx, hy)
    ax.add_patch(Polygon(_footprint(sc.start, hx, hy), closed=True, fill=False, ec="k",
                         lw=1.2, ls="--", zorder=4, label="start"))  # fmt: skip
    ax.add_patch(Polygon(_footprint(sc.absolute_goal(), hx, hy), closed=True, fill=False,
                         ec=COLORS["goal"], lw=2.2, zorder=4, label="goal"))  # fmt: skip
    ax.plot([], [], color="0.4", lw=0.9, ls=":", label="tool tip paths (dotted)")
    _reach_region(ax)
    pts = [ref.slider_pose[:, :2], np.array([[-0.08, -REACH[1] - 0.05], [REACH[1] + 0.05, 0.08]])]
    pts += [ro.slider_pose[:, :2] for ro in runs.values()]
    pts += [np.array([[x - h, y - h], [x + h, y + h]]) for x, y, h, _ in sc.absolute_obstacles()]
    lo, hi = np.vstack(pts).min(axis=0) - 0.05, np.vstack(pts).max(axis=0) + 0.05
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set(xlabel="x [m]", ylabel="y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title(f"top view in the arm's base frame (table in beige, slider every 1/{FOOTPRINTS}"
                 " of each run)", fontsize="medium")  # fmt: skip


def _series(sc: Scenario, model: ArmPushingModel, plan: Plan, roll: ArmRollout | None,
            label: str) -> tuple[dict, dict]:  # fmt: skip
    """Panels (joints against limits, torques against limits, link clearances) and titles."""
    path = joint_path(plan, sc, model)
    t, span = path.t, model.q_hi - model.q_lo
    who = f"MuJoCo {label}" if roll is not None else "plan"
    if roll is not None:
        tq, q, tau = roll.t, (roll.q - model.q_lo) / span, np.abs(roll.tau) / model.effort
    else:
        tq, q = t, (path.q - model.q_lo) / span
        tau = np.abs(path.torques(model)) / model.effort
    tt = tq if roll is not None else t[1:]
    names = list(model.joints)
    series = {
        "joint position in range [-]": {n: (tq, q[:, k]) for k, n in enumerate(names)},
        "|torque| / limit [-]": {n: (tt, tau[:, k]) for k, n in enumerate(names)},
    }
    titles = {"joint position in range [-]": f"joints, {who} (0 and 1: the limits)",
              "|torque| / limit [-]": f"torques, {who} (1: the limit)",
              "clearance [m]": "smallest arm and tool distances"}  # fmt: skip
    dist = distances(model, path.q, path.x, all_pairs(model, constrained=False))
    per: dict[str, np.ndarray] = {}
    for p, d in dist.items():
        per[p.other] = np.minimum(per.get(p.other, np.inf), d)
    panel = {f"plan (Coal): arm to {k}": (t, v) for k, v in per.items()}
    if roll is not None:
        panel[f"MuJoCo {label}: arm to obstacles, table"] = (roll.t, roll.link_clearance)
    series["clearance [m]"] = panel
    return series, titles


def _replan_panel(ax, replans, budget_s: float | None) -> None:
    """Re-plan wall times [ms] against the budget, fallbacks marked by cause."""
    from toolkit.viz.plots import draw_replans

    late = [bool(r.fallback and r.reason.missed_deadline) for r in replans]
    failed = [bool(r.fallback and not lt) for r, lt in zip(replans, late, strict=True)]
    draw_replans(ax, [r.t for r in replans], [1e3 * r.solve_time_s for r in replans],
                 "re-plan time [ms]", None if budget_s is None else 1e3 * budget_s,
                 {"fallback: out of time": late, "fallback: solve failed": failed})  # fmt: skip
    for line in ax.get_lines():  # the budget's unit in its legend entry
        if line.get_label().startswith("budget"):
            line.set_label(f"budget {1e3 * budget_s:.0f} ms")
    ax.legend(fontsize="small", loc="upper left", ncol=2)
    ax.set_title("closed-loop re-plans (wall time)", fontsize="medium")


def arm_figure(sc: Scenario, model: ArmPushingModel, plan: Plan, runs: dict[str, ArmRollout],
               replans=None, budget_s: float | None = None, title: str = "") -> Figure:  # fmt: skip
    """The figure of an arm push: the top view, then joints, torques, clearances, re-plans.

    The re-plan panel (times in ms against the budget) is drawn with a closed loop only.

    Args:
        sc: The scenario.
        model: Its model.
        plan: The joint plan.
        runs: MuJoCo run name ("open loop", "closed loop") -> rollout (may be empty).
        replans: The closed loop's re-plan records, or None.
        budget_s: The re-plans' time budget [s] (drawn in ms), or None.
        title: The figure's title.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from toolkit.viz.plots import draw_panel

    label = "closed loop" if "closed loop" in runs else "open loop"
    series, titles = _series(sc, model, plan, runs.get(label), label)
    cells = len(series) + bool(replans)
    rows = int(np.ceil(cells / 2))
    fig = Figure(figsize=(12, 6.0 + 2.8 * rows))
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(1 + rows, 2, height_ratios=[6.0 / 2.8] + [1] * rows)
    draw_top_view(fig.add_subplot(grid[0, :]), sc, model, plan, runs)
    axes = [fig.add_subplot(grid[1 + k // 2, k % 2]) for k in range(cells)]
    for ax, (name, panel) in zip(axes, series.items(), strict=False):
        draw_panel(ax, name, panel)
        ax.set_title(titles.get(name, ""), fontsize="medium")
        joints = name != "clearance [m]"
        ax.legend(fontsize="x-small", ncol=4 if joints else 1, loc="best")
        ax.set_xlabel("t [s]")
    if replans:
        _replan_panel(axes[-1], replans, budget_s)
        axes[-1].set_xlabel("t [s]")
    if title:
        fig.suptitle(title, fontweight="bold")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.97))
    return fig


def write_plots(path: Path, sc: Scenario, model: ArmPushingModel, plan: Plan,
                runs: dict[str, ArmRollout], replans=None, budget_s: float | None = None,
                title: str = "") -> Path:  # fmt: skip
    """Write :func:`arm_figure` to a PNG (atomically) and return its path."""
    from toolkit.viz.plots import save_figure

    return save_figure(arm_figure(sc, model, plan, runs, replans, budget_s, title), path)
