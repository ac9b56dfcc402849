"""Playback and figures: meshcat scenes from MJCF, animated HTML export, matplotlib plots."""

from toolkit.viz.animate import (
    BodyTrajectory,
    CameraView,
    Marker,
    build_animation,
    ghost_color,
    with_legend,
    write_animation_html,
)
from toolkit.viz.common import VizError
from toolkit.viz.plots import (
    draw_panel,
    draw_replans,
    plot_residuals,
    plot_time_series,
    save_figure,
    time_series_figure,
)
from toolkit.viz.scene import SceneModel, draw_scene, load_scene
from toolkit.viz.session import (
    meshcat_session,
    read_html_commands,
    render_html_to_png,
    static_html,
)

__all__ = [
    "BodyTrajectory",
    "CameraView",
    "Marker",
    "SceneModel",
    "VizError",
    "build_animation",
    "draw_panel",
    "draw_replans",
    "draw_scene",
    "ghost_color",
    "load_scene",
    "meshcat_session",
    "plot_residuals",
    "plot_time_series",
    "read_html_commands",
    "render_html_to_png",
    "save_figure",
    "static_html",
    "time_series_figure",
    "with_legend",
    "write_animation_html",
]
