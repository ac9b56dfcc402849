"""Matplotlib figures (Agg, no pyplot): time-series panels, homotopy residuals, re-plan times."""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from toolkit.errors import DataError
from toolkit.viz.common import VizError, atomic_write_bytes

ArrayLike = np.ndarray | Sequence[float]
#: One curve: values on the common time grid, or an explicit (times, values) pair.
Curve = ArrayLike | tuple[ArrayLike, ArrayLike]
#: One panel: a curve (columns become separate lines), or label → curve to overlay.
Panel = Curve | Mapping[str, Curve]

_RESIDUAL_FLOOR = 1e-16
_LINESTYLES = ("-", "--", ":", "-.")
_FLAG_STYLES = (("x", "tab:red"), ("v", "black"), ("s", "tab:purple"))


def _curve(name: str, value: Curve, t: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Resolve a curve to (times (n,), values (n, k))."""
    if isinstance(value, tuple) and len(value) == 2:
        tt, y = np.asarray(value[0], dtype=float).ravel(), np.asarray(value[1], dtype=float)
    else:
        y = np.asarray(value, dtype=float)
        if t is None:
            tt = np.arange(len(y), dtype=float)
        elif len(y) == len(t):
            tt = t
        elif len(y) == len(t) - 1:
            tt = t[1:]  # controls / algebraic variables live at the interval ends t_1..t_N
        else:
            raise DataError(
                f"series {name!r} has {len(y)} samples; the time grid has {len(t)} "
                f"(give (times, values) for another grid)"
            )
    if y.ndim == 1:
        y = y[:, None]
    if y.ndim != 2 or len(y) != len(tt):
        raise DataError(f"series {name!r}: values {y.shape} do not match times {tt.shape}")
    return tt, y


def plot_residuals(
    ax: Axes,
    residuals: ArrayLike | Mapping[str, ArrayLike],
    deltas: ArrayLike | None = None,
    tol: float | None = None,
) -> None:
    """Draw complementarity residuals per homotopy step on a log scale.

    Args:
        ax: Axes to draw on.
        residuals: One value per homotopy step, or name → values (e.g. "max min(a, b)",
            "max a·b"). Values at or below 0 are drawn at 1e-16.
        deltas: Relaxation parameter δ per step (drawn dashed), optional.
        tol: A target residual drawn as a horizontal line, optional.
    """
    series = residuals if isinstance(residuals, Mapping) else {"residual": residuals}
    if not series:
        raise DataError("no complementarity residuals to plot")
    for label, vals in series.items():
        v = np.asarray(vals, dtype=float).ravel()
        if v.size == 0 or not np.all(np.isfinite(v)):
            raise DataError(f"residuals {label!r} must be a non-empty finite sequence")
        steps = np.arange(1, v.size + 1)
        ax.semilogy(steps, np.maximum(v, _RESIDUAL_FLOOR), "o-", label=label)
    if deltas is not None:
        dv = np.asarray(deltas, dtype=float).ravel()
        ax.semilogy(np.arange(1, dv.size + 1), np.maximum(dv, _RESIDUAL_FLOOR), "k--", label="δ")
    if tol is not None:
        ax.axhline(tol, color="tab:red", lw=0.8, ls=":", label=f"tol {tol:g}")
    ax.set_xlabel("homotopy step")
    ax.set_ylabel("complementarity residual")
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")


def time_series_figure(
    series: Mapping[str, Panel],
    t: ArrayLike | None = None,
    *,
    residuals: ArrayLike | Mapping[str, ArrayLike] | None = None,
    deltas: ArrayLike | None = None,
    residual_tol: float | None = None,
    replan_times: ArrayLike | None = None,
    replan_values: ArrayLike | None = None,
    replan_label: str = "solve time [s]",
    replan_budget: float | None = None,
    replan_fallbacks: ArrayLike | Mapping[str, ArrayLike] | None = None,
    replan_lines: bool = True,
    labels: Mapping[str, Sequence[str]] | None = None,
    colors: Mapping[str, object] | None = None,
    title: str | None = None,
    steps: Sequence[str] = (),
    panel_height: float = 1.8,
    width: float = 8.0,
) -> Figure:
    """A figure with one time-series panel per name, plus optional residual / re-plan panels.

    Args:
        series: Panel name (put the unit in it, e.g. "f_n [N]") → values on ``t`` ((T,) or
            (T, k); T = len(t) - 1 is drawn at the interval ends t[1:]), or a (times, values)
            pair, or label → such a curve to overlay several (e.g. plan and sim).
        t: Common time grid [s] (default: sample index).
        residuals: Complementarity residual per homotopy step (one or name → values).
        deltas: δ per homotopy step, drawn with the residuals.
        residual_tol: Target residual line.
        replan_times: Times of re-plans [s]: dotted lines on every time panel and a panel.
        replan_values: A value per re-plan (e.g. its solve time) for the re-plan panel.
        replan_label: Y label of the re-plan panel.
        replan_budget: A time budget per re-plan drawn as a horizontal line [s].
        replan_fallbacks: One flag per re-plan, or label → flags; flagged ones (e.g.
            fallbacks) are marked.
        replan_lines: Draw the re-plan instants as dotted lines on every time panel.
        labels: Panel name → one label per column.
        colors: Curve label → matplotlib colour, the same in every panel (e.g. plan, sim).
        title: Figure title.
        steps: Panel names drawn as step functions (values held over each interval).
        panel_height: Height of each panel [in].
        width: Figure width [in].

    Returns:
        The matplotlib Figure (Agg canvas attached; save with :func:`save_figure`).
    """
    if not series and residuals is None and replan_times is None:
        raise DataError("nothing to plot: no series, residuals or re-plan times")
    tg = None if t is None else np.asarray(t, dtype=float).ravel()
    rp = None if replan_times is None else np.asarray(replan_times, dtype=float).ravel()
    n_panels = len(series) + (residuals is not None) + (rp is not None)
    fig = Figure(figsize=(width, panel_height * n_panels + (0.4 if title else 0.0)))
    FigureCanvasAgg(fig)
    axes = fig.subplots(n_panels, 1, squeeze=False)[:, 0]
    time_axes = list(axes[: len(series)])
    for ax, (name, panel) in zip(time_axes, series.items(), strict=False):
        draw_panel(ax, name, panel, tg, (labels or {}).get(name), name in steps, colors)
    if rp is not None:
        for ax in time_axes if replan_lines else ():
            for tr in rp:
                ax.axvline(tr, color="0.5", lw=0.6, ls=":")
        ax = axes[len(series)]
        draw_replans(ax, rp, replan_values, replan_label, replan_budget, replan_fallbacks)
        time_axes.append(ax)
    if time_axes:
        time_axes[-1].set_xlabel("t [s]" if tg is not None or rp is not None else "sample")
        for ax in time_axes[1:]:
            ax.sharex(time_axes[0])
    if residuals is not None:
        plot_residuals(axes[-1], residuals, deltas, residual_tol)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def draw_panel(
    ax: Axes,
    name: str,
    panel: Panel,
    tg: np.ndarray | None = None,
    cols: Sequence[str] | None = None,
    step: bool = False,
    colors: Mapping[str, object] | None = None,
) -> None:
    """One time-series panel: every curve of ``panel``, one line per column.

    Curves of one column each get a colour per curve (``colors[label]`` when given) and a
    line style per curve; curves of several columns get a colour per column and a line style
    per curve.

    Args:
        ax: Axes to draw on.
        name: Panel name (the y label).
        panel: A curve, or label → curve (see :func:`time_series_figure`).
        tg: Common time grid [s], or None.
        cols: One label per column, or None.
        step: Draw step functions (values held over each interval).
        colors: Curve label → colour.
    """
    curves = panel if isinstance(panel, Mapping) else {"": panel}
    resolved = [(label, *_curve(f"{name}/{label}" if label else name, value, tg))
                for label, value in curves.items()]  # fmt: skip
    single = all(y.shape[1] == 1 for _, _, y in resolved)
    for li, (label, tt, y) in enumerate(resolved):
        style = {"ls": _LINESTYLES[li % len(_LINESTYLES)]}
        if cols is not None and len(cols) != y.shape[1]:
            raise DataError(f"{len(cols)} labels for {y.shape[1]} columns of {name!r}")
        for j in range(y.shape[1]):
            col = cols[j] if cols is not None else (f"[{j}]" if y.shape[1] > 1 else "")
            lab = " ".join(s for s in (label, col) if s) or None
            if colors is not None and label in colors and (single or y.shape[1] == 1):
                style["color"] = colors[label]
            elif len(curves) > 1:
                style["color"] = f"C{(li if single else j) % 10}"
            else:
                style["color"] = None
            if step:
                ax.step(tt, y[:, j], where="pre", label=lab, **style)
            else:
                ax.plot(tt, y[:, j], label=lab, **style)
    _readable_limits(ax, [y for _, _, y in resolved])
    ax.set_ylabel(name)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small", loc="best")


def _readable_limits(ax: Axes, values: Sequence[np.ndarray]) -> None:
    """No offset notation, and a constant (or round-off flat) curve gets a visible span."""
    ax.ticklabel_format(axis="y", useOffset=False)
    finite = np.concatenate([v[np.isfinite(v)].ravel() for v in values] or [np.zeros(0)])
    if finite.size == 0:
        return
    lo, hi = float(finite.min()), float(finite.max())
    if hi - lo < 1e-9 * max(1.0, abs(lo), abs(hi)):
        mid = 0.0 if max(abs(lo), abs(hi)) < 1e-9 else 0.5 * (lo + hi)
        pad = max(0.1 * abs(mid), 1e-3)
        ax.set_ylim(mid - pad, mid + pad)


def draw_replans(
    ax: Axes,
    rp: np.ndarray,
    values: ArrayLike | None = None,
    label: str = "solve time [s]",
    budget: float | None = None,
    flagged: ArrayLike | Mapping[str, ArrayLike] | None = None,
    flag_label: str = "fallback",
) -> None:
    """The re-plan panel: a stem per re-plan value (or the instants), the budget, flagged ones.

    Args:
        ax: Axes to draw on.
        rp: Re-plan times [s].
        values: A value per re-plan (e.g. its solve time), or None to draw the instants.
        label: Y label.
        budget: A horizontal budget line (same unit as the values), or None.
        flagged: One flag per re-plan (flagged re-plans get a red cross), or label → flags
            to mark several kinds (crosses, triangles, squares); the legend counts each.
        flag_label: Legend label of the flagged re-plans (one kind).
    """
    rp = np.asarray(rp, dtype=float).ravel()
    if values is not None:
        v = np.asarray(values, dtype=float).ravel()
        if v.shape != rp.shape:
            raise DataError(f"{v.size} re-plan values for {rp.size} re-plan times")
        ax.stem(rp, v, basefmt=" ", label="re-plan")
        ax.set_ylabel(label)
    else:
        v = np.zeros_like(rp)
        ax.eventplot([rp], colors="tab:purple")
        ax.set_yticks([])
        ax.set_ylabel("re-plans")
    if budget is not None:
        ax.axhline(budget, color="tab:red", lw=1.0, ls="--", label=f"budget {budget:g}")
    groups = {}
    if isinstance(flagged, Mapping):
        groups = dict(flagged)
    elif flagged is not None:
        groups = {flag_label: flagged}
    for (label, mask), (mk, col) in zip(groups.items(), _FLAG_STYLES * len(groups),
                                       strict=False):  # fmt: skip
        f = np.asarray(mask, dtype=bool).ravel()
        if f.shape != rp.shape:
            raise DataError(f"{f.size} re-plan flags for {rp.size} re-plan times")
        if f.any():
            ax.plot(rp[f], v[f], mk, color=col, ms=8, mew=2, label=f"{label} ({int(f.sum())})")
    if values is not None:
        top = max(float(np.max(v, initial=0.0)), budget or 0.0)
        ax.set_ylim(0.0, 1.35 * top if top > 0 else 1.0)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small", loc="upper left", ncol=3)


def save_figure(fig: Figure, path: str | os.PathLike, dpi: int = 120) -> Path:
    """Save a figure as PNG atomically (rendered in memory first, then temp file + os.replace).

    Args:
        fig: The figure.
        path: Destination ``.png``.
        dpi: Resolution [1/in].

    Returns:
        The PNG path.
    """
    buf = io.BytesIO()
    if fig.canvas is None or not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    try:
        fig.savefig(buf, format="png", dpi=dpi)
    except (ValueError, RuntimeError) as exc:
        raise VizError(f"cannot render the figure for {path}: {exc}") from exc
    return atomic_write_bytes(path, buf.getvalue())


def plot_time_series(
    path: str | os.PathLike, series: Mapping[str, Panel], t: ArrayLike | None = None, **kwargs
) -> Path:
    """Write a :func:`time_series_figure` to a PNG file (atomically) and return its path."""
    dpi = kwargs.pop("dpi", 120)
    return save_figure(time_series_figure(series, t, **kwargs), path, dpi=dpi)
