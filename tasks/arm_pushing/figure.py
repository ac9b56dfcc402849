"""plots.png of an arm push: the top view (slider, obstacles, base, reach) first, then series."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Wedge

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


def _reach_region(ax) -> None:
    """The arm's base and the annular sector its goals may lie in (REACH x BEARING)."""
    lo, hi = REACH
    b0, b1 = np.degrees(BEARING)
    ax.add_patch(Wedge((0, 0), hi, b0, b1, width=hi - lo, fc=(0.2, 0.4, 0.9, 0.08),
                       ec=(0.2, 0.4, 0.9, 0.6), ls="--", lw=1.0, zorder=1,
                       label=f"goal region\n({lo}-{hi} m, {b0:.0f} to {b1:.0f} deg)"))  # fmt: skip
    ax.plot(0, 0, "k^", ms=9, zorder=6, label="arm base (its axis)")


def draw_top_view(ax, sc: Scenario, model: ArmPushingModel, plan: Plan,
                  runs: dict[str, ArmRollout]) -> None:  # fmt: skip
    """The point pusher's top view (slider, tool tip paths, obstacles) with base and reach.

    Args:
        ax: The axes.
        sc: The scenario.
        model: Its model.
        plan: The joint plan.
        runs: MuJoCo run name ("open loop", "closed loop") -> its rollout.
    """
    from tasks.pushing.figure import draw_top_view as pusher_top_view

    task = push_task(sc)
    ref = pusher_reference(plan, task, model.params)
    paths = {"plan": (ref.t, ref.slider_pose, ref.pusher_xy)}
    for name, ro in runs.items():
        paths[name] = (ro.t, ro.slider_pose, ro.tip_xy)
    pusher_top_view(ax, task, model.params, paths, TABLE_HALF)
    _reach_region(ax)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    ax.set_xlim(min(x0, -0.08), max(x1, REACH[1] + 0.05))
    ax.set_ylim(min(y0, -REACH[1] - 0.05), max(y1, 0.08))
    ax.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title("top view in the arm's base frame (slider footprints along each run; tool "
                 "tip paths dotted)", fontsize="medium")  # fmt: skip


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
