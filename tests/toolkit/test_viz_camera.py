"""Camera framing: the bounds of what moves, the orbit target, a camera that sees it all."""

import numpy as np
import pytest

from toolkit.viz.camera import CameraView, focus_bounds, set_camera
from toolkit.viz.trajectory import BodyTrajectory, Marker


class RecordingVisualizer:
    """Stands in for meshcat.Visualizer: records transforms and properties by path."""

    def __init__(self, calls=None, path=""):
        self.calls, self.path = ({} if calls is None else calls), path

    def __getitem__(self, key):
        return RecordingVisualizer(self.calls, key if key.startswith("/") else f"{self.path}/{key}")

    def set_transform(self, T):
        self.calls[(self.path, "transform")] = np.asarray(T)

    def set_property(self, name, value):
        self.calls[(self.path, name)] = value


def test_the_bounds_cover_what_moves_and_markers_but_not_a_far_larger_floor(scene):
    t = np.linspace(0, 1, 3)
    path = np.array([[0.0, 0.0, 0.1], [0.6, -0.2, 0.1], [0.9, 0.4, 0.3]])
    marker = Marker("m", np.array([[-0.7, 0.0, 0.0]]))
    lo, hi = focus_bounds(scene, [BodyTrajectory(t, {"cube": path})], [marker])
    assert np.all(lo <= path.min(0)) and np.all(hi >= path.max(0))
    # x from the marker to the end of the path: the infinite floor plane is left out
    assert (lo[0], hi[0]) == pytest.approx((-0.7, 0.9))


def camera_offset(bounds, view, aspect=1.6):
    """Camera position relative to the orbit target, in z-up world axes, and the scene shift."""
    vis = RecordingVisualizer()
    set_camera(vis, np.asarray(bounds, dtype=float), view, aspect)
    x, y_up, minus_y = vis.calls[("/Cameras/default/rotated/<object>", "position")]
    return np.array([x, -minus_y, y_up]), vis.calls[("/scene", "transform")][:3, 3]


def test_the_camera_looks_at_the_centre_from_the_asked_direction_at_a_size_proportional_distance():
    bounds = np.array([[-1.0, 0.0, 0.0], [1.0, 2.0, 0.5]])
    view = CameraView(azimuth_deg=30.0, elevation_deg=20.0)
    off, shift = camera_offset(bounds, view)
    np.testing.assert_allclose(shift, -bounds.mean(0))  # the centre moves to the origin
    np.testing.assert_allclose(np.degrees(np.arctan2(off[1], off[0])), 30.0)
    np.testing.assert_allclose(np.degrees(np.arcsin(off[2] / np.linalg.norm(off))), 20.0)
    double, _ = camera_offset(2 * bounds, view)
    np.testing.assert_allclose(double, 2 * off)  # twice the content, twice as far
    narrow, _ = camera_offset(bounds, view, aspect=0.5)
    assert np.linalg.norm(narrow) > 1.5 * np.linalg.norm(off)  # a narrow view backs off
    fixed, shift = camera_offset(bounds, CameraView(distance=3.0, target=(1.0, 1.0, 1.0)))
    assert np.linalg.norm(fixed) == pytest.approx(3.0)
    np.testing.assert_allclose(shift, [-1.0, -1.0, -1.0])
