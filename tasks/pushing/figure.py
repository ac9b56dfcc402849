"""plots.png of a pushing run: the top-down view of the table, then the time series."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle

from tasks.pushing.outputs import COLORS, footprint
from tasks.pushing.reference import PushReference
from tasks.pushing.scenarios import Scenario
from tasks.pushing.sim import Rollout
from toolkit.control.replanning import Deadline
from toolkit.plan import Plan

FOOTPRINTS = 8
"""Slider footprints drawn along each trajectory of the top-down view (plus the start)."""

_LABELS = {"plan": "plan", "open loop": "MuJoCo open loop", "closed loop": "MuJoCo closed loop"}


def _runs(ref: PushReference, rollout: Rollout | None, closed: Rollout | None) -> dict:
    """Map run name -> (t, slider pose (K, 3), pusher xy (K, 2)) of the plan and the MuJoCo runs."""
    out = {"plan": (ref.t, ref.slider_pose, ref.pusher_xy)}
    for name, ro in (("open loop", rollout), ("closed loop", closed)):
        if ro is not None:
            out[name] = (ro.t, ro.slider_pose, ro.pusher_xy)
    return out


def pose_at(t: np.ndarray, pose: np.ndarray, tk: float) -> np.ndarray:
    """Planar pose (3,) at time tk [s], linear between samples (as the clearance audit)."""
    return np.array([np.interp(tk, t, pose[:, j]) for j in range(3)])


def _mark_audit(ax, audit: dict | None, runs: dict, params) -> None:
    """The plan's footprint where the clearance audit found it deepest in an obstacle."""
    if not audit or audit.get("passed", True) or audit.get("worst_time_s") is None:
        return
    t, pose, _ = runs["plan"]
    p = pose_at(t, pose, audit["worst_time_s"])
    label = f"audit: in {audit['worst_obstacle']} at t = {audit['worst_time_s']:.2f} s"
    ax.add_patch(
        Polygon(
            footprint(p, params.half_x, params.half_y),
            closed=True,
            fill=True,
            fc=(0.9, 0.1, 0.1, 0.35),
            ec="red",
            lw=1.5,
            zorder=5,
            label=label,
        )
    )


def draw_top_view(ax, task: Scenario, params, runs: dict, table_half, audit=None) -> None:
    """Table, obstacles, start and goal footprints, slider footprints and pusher paths."""
    hx, hy = params.half_x, params.half_y
    _mark_audit(ax, audit, runs, params)
    pts = [np.asarray(task.start[:2]), np.asarray(task.goal[:2])]
    for ob in task.obstacles:
        c, half, _ = ob.planar_footprint()
        ax.add_patch(Rectangle(c - half, *(2 * half), color="0.35", zorder=2))
        pts.append(c - half)
        pts.append(c + half)
    for name, (t, pose, pusher) in runs.items():
        col = COLORS[name]
        ax.plot(pose[:, 0], pose[:, 1], color=col, lw=1.8, label=f"{_LABELS[name]}: slider")
        ax.plot(pusher[:, 0], pusher[:, 1], color=col, lw=0.9, ls=":")
        for tk in np.linspace(t[0], t[-1], FOOTPRINTS + 1)[1:]:
            ax.add_patch(
                Polygon(
                    footprint(pose_at(t, pose, tk), hx, hy),
                    closed=True,
                    fill=False,
                    ec=col,
                    lw=0.9,
                    alpha=0.8,
                    zorder=3,
                )
            )
        pts += [pose[:, :2].min(0), pose[:, :2].max(0)]
    ax.add_patch(
        Polygon(
            footprint(task.start, hx, hy),
            closed=True,
            fill=False,
            ec="k",
            lw=1.2,
            ls="--",
            zorder=4,
            label="start",
        )
    )
    ax.add_patch(
        Polygon(
            footprint(task.goal, hx, hy),
            closed=True,
            fill=False,
            ec=COLORS["goal"],
            lw=2.2,
            zorder=4,
            label="goal",
        )
    )
    ax.plot([], [], color="0.4", lw=0.9, ls=":", label="pusher paths (dotted)")
    if task.obstacles:
        ax.add_patch(Rectangle((0, 0), 0, 0, color="0.35", label="obstacles"))
    lo, hi = np.min(pts, axis=0) - 0.08, np.max(pts, axis=0) + 0.08
    th = np.asarray(table_half, float)
    ax.add_patch(Rectangle(-th, *(2 * th), color=(0.96, 0.93, 0.86), zorder=0))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title(
        f"top view (table in beige, slider every 1/{FOOTPRINTS} of the run)", fontsize="medium"
    )


def _phased(plan: Plan, ref: PushReference, get, nodes: bool) -> tuple:
    """(times on the reference's clock, values) of one trajectory, phase by phase.

    Later phases of a mode sequence are shifted past the face changes of the reference and
    separated by a NaN row (no line across a face change). Interval values (nodes False)
    get their first value at the phase's start too: a value acts on the interval before it.
    """
    ts, vs = [], []
    for ph in plan.phases:
        t = plan.t(ph) if nodes else plan.t_intervals(ph)
        v = np.asarray(get(ph), float).reshape(len(t), -1)
        if not nodes:
            t, v = np.r_[plan.t(ph)[0], t], np.vstack([v[:1], v])
        shift = ref.phase_t0.get(ph, plan.t(ph)[0]) - plan.t(ph)[0]
        if ts:
            ts.append([np.nan])
            vs.append(np.full((1, v.shape[1]), np.nan))
        ts.append(t + shift)
        vs.append(v)
    return np.concatenate(ts), np.vstack(vs)


def _series(plan: Plan, task: Scenario, runs: dict, ref: PushReference) -> dict:
    """The time-series panels: pose (heading in degrees), contact point, forces, slips."""
    series = {}
    for i, lab in enumerate(("x [m]", "y [m]", "heading [deg]")):
        scale = np.degrees(1.0) if i == 2 else 1.0
        series[lab] = {_LABELS[n]: (t, pose[:, i] * scale) for n, (t, pose, _) in runs.items()}
    faces = list(dict.fromkeys(task.faces))
    series["contact point s [m]"] = {
        f: _phased(plan, ref, lambda ph, i=i: plan.x("x", ph)[:, 3 + i], True)
        for i, f in enumerate(faces)
    }
    series["force [N]"] = {
        "f_n": _phased(plan, ref, lambda ph: plan.u("fn", ph)[:, 0], False),
        "f_t": _phased(plan, ref, lambda ph: plan.u("ft", ph)[:, 0], False),
    }
    series["slip rate [m/s]"] = {
        "ds+": _phased(plan, ref, lambda ph: plan.y("dsp", ph)[:, 0], False),
        "ds-": _phased(plan, ref, lambda ph: plan.y("dsm", ph)[:, 0], False),
    }
    return series


def _replan_panel(ax, replans, deadline: Deadline | None) -> None:
    """Re-plan wall times against the budget and a homotopy step's share, fallbacks by cause."""
    from toolkit.viz.plots import draw_replans

    late = [r.fallback and r.reason.missed_deadline for r in replans]
    failed = [r.fallback and not lt for r, lt in zip(replans, late, strict=True)]
    budget_s = None if deadline is None else deadline.time_budget_s
    draw_replans(
        ax,
        [r.t for r in replans],
        [1e3 * r.solve_time_s for r in replans],
        "re-plan time [ms]",
        None if budget_s is None else 1e3 * budget_s,
        {"fallback: out of time": late, "fallback: solve failed": failed},
    )
    if budget_s is not None:  # the share of the budget one homotopy step may use
        step = 1e3 * deadline.step_budget_s
        ax.axhline(step, color="tab:red", lw=0.8, ls=":", label=f"Ipopt step limit {step:.0f}")
        ax.legend(fontsize="small", loc="upper left", ncol=2)


def pushing_figure(
    plan: Plan,
    task: Scenario,
    params,
    ref: PushReference,
    rollout: Rollout | None = None,
    closed: Rollout | None = None,
    replans=None,
    deadline: Deadline | None = None,
    table_half=(1.5, 1.5),
    title: str | None = None,
    audit: dict | None = None,
) -> Figure:
    """The figure of a run: top view first, then the time series.

    After the top view: pose (heading in degrees), contact, force and slip panels, the
    re-plan times against the budget (fallbacks marked) and, with several steps, the
    homotopy residuals.

    Args:
        plan: The solved plan.
        task: Its scenario.
        params: The slider parameters (half sizes).
        ref: The plan's pusher reference.
        rollout: The MuJoCo open-loop rollout, or None.
        closed: The MuJoCo closed-loop rollout, or None.
        replans: Re-plan records (:class:`toolkit.control.ReplanRecord`), or None.
        deadline: The re-plans' deadline (its budget is drawn), or None.
        table_half: Half sizes of the table [m].
        title: Figure title.
        audit: The plan's audit (:func:`tasks.pushing.validate.audit`); a failed clearance
            audit is marked in the top view.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from toolkit.viz.plots import draw_panel, plot_residuals

    runs = _runs(ref, rollout, closed)
    series = _series(plan, task, runs, ref)
    log = plan.stats.get("homotopy_log") or []
    log = [e for e in log if np.isfinite(e.get("residual", np.nan))]
    extra = (["re-plans"] if replans else []) + (["homotopy"] if len(log) > 1 else [])
    rows = int(np.ceil((len(series) + len(extra)) / 2))
    fig = Figure(figsize=(11, 5.5 + 2.2 * rows))
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(1 + rows, 2, height_ratios=[5.5 / 2.2] + [1] * rows)
    draw_top_view(fig.add_subplot(grid[0, :]), task, params, runs, table_half, audit)
    cells = [fig.add_subplot(grid[1 + k // 2, k % 2]) for k in range(len(series) + len(extra))]
    colors = {_LABELS[n]: COLORS[n] for n in runs}
    for ax, (name, panel) in zip(cells, series.items(), strict=False):
        draw_panel(ax, name, panel, colors=colors, step=name in ("force [N]", "slip rate [m/s]"))
        ax.set_xlabel("t [s]")
    rest = cells[len(series) :]
    if replans:
        ax = rest.pop(0)
        _replan_panel(ax, replans, deadline)
        ax.set_xlabel("t [s]")
    if len(log) > 1:
        plot_residuals(
            rest.pop(0), [e.get("residual", np.nan) for e in log], [e["delta"] for e in log], 1e-6
        )
    if title:
        fig.suptitle(title, fontweight="bold")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.975))
    return fig


def write_plots(
    path: Path,
    plan: Plan,
    task: Scenario,
    params,
    ref: PushReference,
    rollout: Rollout | None = None,
    closed: Rollout | None = None,
    replans=None,
    deadline: Deadline | None = None,
    table_half=(1.5, 1.5),
    audit: dict | None = None,
    title: str | None = None,
) -> Path:
    """Write :func:`pushing_figure` to a PNG (atomically) and return its path."""
    from toolkit.viz.plots import save_figure

    fig = pushing_figure(
        plan,
        task,
        params,
        ref,
        rollout,
        closed,
        replans,
        deadline,
        table_half,
        title or f"pusher-slider: {task.name}",
        audit,
    )
    return save_figure(fig, path)
