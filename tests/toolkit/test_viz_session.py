"""Headless meshcat servers and browser rendering: shut down, busy ports, time-outs, errors."""

import os
import socket
import sys

import numpy as np
import pytest
from PIL import Image

from toolkit.errors import ToolkitError
from toolkit.viz.animate import write_animation_html
from toolkit.viz.common import VizError
from toolkit.viz.session import (
    meshcat_session,
    read_html_commands,
    render_html_to_png,
    static_html,
)


def test_meshcat_server_is_shut_down_even_when_the_body_raises():
    with pytest.raises(ZeroDivisionError):
        with meshcat_session() as vis:
            pid = vis.window.server_pid
            os.kill(pid, 0)  # alive inside the block
            raise ZeroDivisionError
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def _hold_first_free_port(start: int) -> socket.socket:
    for port in range(start, start + 200):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            s.bind(("127.0.0.1", port))
            s.listen(1)
            return s
        except OSError:
            s.close()
    raise RuntimeError("no free port")


def test_busy_ports_are_skipped_and_the_scene_still_comes_back(scene):
    held = [_hold_first_free_port(6000), _hold_first_free_port(7000)]
    try:
        busy = {s.getsockname()[1] for s in held}
        with meshcat_session(timeout_s=30) as vis:
            web_port = int(vis.url().rsplit(":", 1)[1].split("/")[0])
            zmq_port = int(vis.window.zmq_url.rsplit(":", 1)[1])
            vis["probe"].set_object(__import__("meshcat").geometry.Box([1, 2, 3]))
            html = static_html(vis)
        assert web_port not in busy and zmq_port not in busy
        assert [c["path"] for c in read_html_commands(html)] == ["/meshcat/probe"]
    finally:
        for s in held:
            s.close()


def test_a_server_that_never_starts_raises_instead_of_hanging(tmp_path):
    stuck = [sys.executable, "-c", "import time; time.sleep(60)"]
    with pytest.raises(VizError, match="did not report"):
        with meshcat_session(timeout_s=1.0, server_command=stuck):
            pass
    dead = [sys.executable, "-c", "raise SystemExit(3)"]
    with pytest.raises(VizError, match="exited early with code 3"):
        with meshcat_session(timeout_s=10.0, server_command=dead):
            pass


def test_render_html_to_png_names_the_missing_browser(tmp_path, monkeypatch):
    html = tmp_path / "a.html"
    html.write_text("<html></html>")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(VizError, match="apt-get install -y chromium"):
        render_html_to_png(html, tmp_path / "a.png")
    assert not (tmp_path / "a.png").exists()
    assert isinstance(VizError("x"), ToolkitError)


@pytest.mark.slow
def test_chromium_renders_the_scene_with_the_red_cube_visible(scene, tmp_path):
    html = write_animation_html(tmp_path / "s.html", scene)
    png = render_html_to_png(html, tmp_path / "s.png", width=640, height=400)
    img = np.asarray(Image.open(png).convert("RGB"), dtype=int)
    assert img.shape == (400, 640, 3)
    red = (img[..., 0] > 150) & (img[..., 1] < 80) & (img[..., 2] < 80)
    assert red.sum() > 200  # the cube (material rgba 0.8 0.1 0.1) is in view
