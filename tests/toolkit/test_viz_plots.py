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
