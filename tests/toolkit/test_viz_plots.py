"""Matplotlib panels: one per series, PNG written atomically, bad series refused."""

import io

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from toolkit.errors import DataError
from toolkit.viz.common import VizError
from toolkit.viz.plots import plot_time_series, save_figure, time_series_figure


def test_plot_png_is_written_non_empty_with_one_panel_per_series(tmp_path):
    t = np.linspace(0, 5, 51)
    series = {
        "pose [m, rad]": {"plan": np.column_stack([t, t, t]), "sim": (t[::5], t[::5, None])},
        "f_n [N]": np.abs(np.cos(t[1:])),  # interval-end values are drawn at t[1:]
    }
    fig = time_series_figure(series, t, residuals=[1e-1, 1e-4, 0.0], replan_times=[1.0, 2.0])
    assert len(fig.axes) == 4
    assert fig.axes[-1].get_yscale() == "log"
    assert fig.axes[1].lines[0].get_xdata()[0] == pytest.approx(t[1])
    path = plot_time_series(tmp_path / "plots" / "p.png", series, t, residuals=[1e-1, 1e-4])
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    img = np.asarray(Image.open(io.BytesIO(data)).convert("L"), dtype=float)
    assert img.shape[0] > 300 and img.std() > 5.0  # drawn, not a blank canvas
    with pytest.raises(DataError, match="samples"):
        time_series_figure({"bad": np.zeros(7)}, t)


def test_a_figure_that_fails_to_render_leaves_the_old_png(tmp_path):
    fig = Figure()
    fig.add_subplot().plot([0, 1], [0, 1])
    png = tmp_path / "fig.png"
    png.write_bytes(b"old png")

    def failing_savefig(buf, **kwargs):
        buf.write(b"\x89PNG partial")
        raise ValueError("cannot render")

    fig.savefig = failing_savefig
    with pytest.raises(VizError, match="cannot render"):
        save_figure(fig, png)
    assert png.read_bytes() == b"old png"
    assert [p.name for p in tmp_path.iterdir()] == ["fig.png"]


def test_single_column_curves_get_one_colour_each_and_named_ones_keep_theirs():
    from matplotlib.colors import to_rgb

    t = np.linspace(0, 1, 11)
    pairs = {f"link{i}|box": t * i for i in range(6)}  # six clearance curves
    fig = time_series_figure({"clearance [m]": pairs, "x [m]": {"plan": t, "sim": t + 1}}, t,
                             colors={"sim": "tab:green"})  # fmt: skip
    lines = fig.axes[0].lines
    assert len({to_rgb(ln.get_color()) for ln in lines}) == 6
    plan, sim = fig.axes[1].lines
    assert to_rgb(sim.get_color()) == to_rgb("tab:green")
    assert to_rgb(plan.get_color()) != to_rgb(sim.get_color())


def test_replan_panel_draws_the_budget_and_marks_the_fallbacks_only():
    rp, vals = np.array([0.1, 0.2, 0.3, 0.4]), np.array([20.0, 150.0, 30.0, 90.0])
    fig = time_series_figure({"x [m]": (rp, rp)}, replan_times=rp, replan_values=vals,
                             replan_budget=140.0, replan_fallbacks=[False, True, False, True],
                             replan_lines=False)  # fmt: skip
    top, panel = fig.axes
    assert not [ln for ln in top.lines if ln.get_linestyle() == ":"]  # no dotted re-plan lines
    budget = [ln for ln in panel.lines if list(ln.get_ydata()) == [140.0, 140.0]]
    assert len(budget) == 1
    marks = [ln for ln in panel.lines if ln.get_marker() == "x"][0]
    np.testing.assert_array_equal(marks.get_xdata(), [0.2, 0.4])
    np.testing.assert_array_equal(marks.get_ydata(), [150.0, 90.0])
    labels = panel.get_legend_handles_labels()[1]
    assert "budget 140" in labels and "fallback (2)" in labels
    with pytest.raises(DataError, match="2 re-plan flags for 4"):
        time_series_figure({}, replan_times=rp, replan_values=vals, replan_fallbacks=[1, 0])


def test_a_flat_curve_gets_a_readable_axis_without_offset_notation():
    t = np.linspace(0, 1, 5)
    fig = time_series_figure({"y [m]": 1e-21 * t, "slip [m/s]": np.full(5, -9.97e-11)}, t)
    for ax in fig.axes:
        lo, hi = ax.get_ylim()
        assert hi - lo >= 1e-3
        assert ax.yaxis.get_major_formatter().get_useOffset() is False


def test_several_kinds_of_flagged_replans_are_marked_and_counted_apart():
    rp, vals = np.array([0.1, 0.2, 0.3, 0.4]), np.array([20.0, 150.0, 30.0, 90.0])
    kinds = {"out of time": [False, True, False, False], "failed": [False, False, False, True],
             "none": [False] * 4}  # fmt: skip
    fig = time_series_figure({}, replan_times=rp, replan_values=vals, replan_fallbacks=kinds)
    panel = fig.axes[0]
    marks = {ln.get_marker(): ln.get_xdata().tolist() for ln in panel.lines if ln.get_marker()
             in ("x", "v", "s")}  # fmt: skip
    assert marks == {"x": [0.2], "v": [0.4]}
    labels = panel.get_legend_handles_labels()[1]
    assert "out of time (1)" in labels and "failed (1)" in labels
    assert not any(lab.startswith("none") for lab in labels)
