"""Headless meshcat sessions (server always shut down) and HTML → PNG rendering with Chromium."""

from __future__ import annotations

import base64
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import meshcat
import umsgpack
import zmq
from meshcat.visualizer import ViewerWindow

from toolkit.viz.common import VizError, atomic_write_bytes

_SERVER_MODULE = "meshcat.servers.zmqserver"
_COMMAND_RE = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')


class _Window(ViewerWindow):
    """A meshcat viewer window on a server we started, with send/receive time-outs."""

    def __init__(self, zmq_url: str, web_url: str, timeout_s: float, server_pid: int):
        self.server_proc = None
        self.server_pid = server_pid
        self.zmq_url = zmq_url
        self.web_url = web_url
        self._timeout_ms = max(1, int(timeout_s * 1000))
        self.connect_zmq()

    def connect_zmq(self) -> None:
        sock = self.context.socket(zmq.REQ)
        sock.setsockopt(zmq.RCVTIMEO, self._timeout_ms)
        sock.setsockopt(zmq.SNDTIMEO, self._timeout_ms)
        sock.setsockopt(zmq.LINGER, 0)
        sock.connect(self.zmq_url)
        self.zmq_socket = sock

    def close(self) -> None:
        self.zmq_socket.close(linger=0)


def _read_lines(stream, out: queue.Queue) -> None:
    """Forward the server's stdout lines to a queue (and keep draining it until EOF)."""
    for raw in iter(stream.readline, b""):
        out.put(raw.decode("utf-8", "replace").strip())
    out.put(None)


def _stop(proc: subprocess.Popen) -> None:
    """Terminate the server process group we started, then kill it if it lingers."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(timeout=5)


@contextmanager
def meshcat_session(
    timeout_s: float = 30.0, server_command: list[str] | None = None
) -> Iterator[meshcat.Visualizer]:
    """Start a private meshcat server on 127.0.0.1, yield a Visualizer, always shut it down.

    The server (the viewer bundled in the meshcat wheel) picks the first free ports from 6000
    (zmq) and 7000 (http) upward, so busy ports are skipped. Every exchange with it has a
    time-out, so a dead or stuck server raises :class:`VizError` instead of hanging, and the
    server's process group is terminated on exit whatever happens.

    Args:
        timeout_s: Time-out for the server start-up and for each command [s].
        server_command: Command that starts the server (default: the meshcat wheel's own);
            it must print ``zmq_url=...`` and ``web_url=...`` lines on stdout.

    Yields:
        A ``meshcat.Visualizer`` connected to the private server (``vis.url()`` is the viewer's
        address, ``vis.window.server_pid`` the server's process id).
    """
    cmd = server_command or [sys.executable, "-u", "-m", _SERVER_MODULE]
    try:
        proc = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
    except OSError as exc:
        raise VizError(f"cannot start the meshcat server {cmd}: {exc}") from exc
    window = None
    reader = None
    try:
        lines: queue.Queue = queue.Queue()
        reader = threading.Thread(target=_read_lines, args=(proc.stdout, lines), daemon=True)
        reader.start()
        urls: dict[str, str] = {}
        while len(urls) < 2:
            try:
                line = lines.get(timeout=timeout_s)
            except queue.Empty:
                raise VizError(
                    f"the meshcat server did not report its URLs within {timeout_s} s"
                ) from None
            if line is None:
                raise VizError(f"the meshcat server exited early with code {proc.wait()}")
            for key in ("zmq_url", "web_url"):
                if line.startswith(key + "="):
                    urls[key] = line[len(key) + 1 :]
        window = _Window(urls["zmq_url"], urls["web_url"], timeout_s, proc.pid)
        yield meshcat.Visualizer(window=window)
    except zmq.Again as exc:
        raise VizError(f"the meshcat server did not answer within {timeout_s} s") from exc
    finally:
        if window is not None:
            window.close()
        _stop(proc)
        if reader is not None:
            reader.join(timeout=2)
        if proc.stdout is not None and (reader is None or not reader.is_alive()):
            proc.stdout.close()


def static_html(vis: meshcat.Visualizer) -> str:
    """Return the self-contained HTML of the scene (``Visualizer.static_html``) or VizError."""
    try:
        return vis.static_html()
    except zmq.Again as exc:
        raise VizError("the meshcat server did not return the scene in time") from exc


def read_html_commands(html: str | os.PathLike) -> list[dict]:
    """Decode the meshcat commands embedded in a static HTML export.

    Args:
        html: The HTML text, or the path of an HTML file.

    Returns:
        The decoded command dictionaries (``type``, ``path``, ``object``/``matrix``/...), in
        the order the viewer replays them.
    """
    text = str(html)
    if not text.lstrip().startswith("<"):
        try:
            text = Path(html).read_text(encoding="utf-8")
        except OSError as exc:
            raise VizError(f"cannot read the HTML file {html}: {exc}") from exc
    return [umsgpack.unpackb(base64.b64decode(b)) for b in _COMMAND_RE.findall(text)]


def find_chromium() -> str:
    """Return the path of a Chromium executable, or raise VizError saying how to install one."""
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    raise VizError(
        "no Chromium found on PATH (needed to render HTML to PNG); "
        "install it with `apt-get install -y chromium`"
    )


def render_html_to_png(
    html_path: str | os.PathLike,
    png_path: str | os.PathLike,
    *,
    width: int = 1280,
    height: int = 800,
    budget_ms: int = 5000,
    timeout_s: float = 60.0,
) -> Path:
    """Render an HTML file to a PNG screenshot with headless Chromium (no GPU, no network).

    The page runs for ``budget_ms`` of virtual time first, so an animation shows the frame at
    about that time. The PNG is written atomically.

    Args:
        html_path: The HTML file (e.g. from :func:`toolkit.viz.animate.write_animation_html`).
        png_path: Destination PNG.
        width: Window width [px].
        height: Window height [px].
        budget_ms: Virtual time the page runs before the screenshot [ms].
        timeout_s: Wall-clock limit for one Chromium run [s] (a stalled run is retried once).

    Returns:
        The PNG path.
    """
    html = Path(html_path).resolve()
    if not html.is_file():
        raise VizError(f"no HTML file at {html}")
    exe = find_chromium()
    dest = Path(png_path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="viz-chromium-") as tmp:
        shot = Path(tmp) / "shot.png"
        cmd = [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--hide-scrollbars",
            "--run-all-compositor-stages-before-draw",
            "--no-first-run",
            f"--user-data-dir={tmp}/profile",
            f"--window-size={int(width)},{int(height)}",
            f"--virtual-time-budget={int(budget_ms)}",
            f"--screenshot={shot}",
            html.as_uri(),
        ]
        for attempt in range(2):  # headless Chromium rarely stalls in virtual time: retry once
            proc = subprocess.Popen(
                cmd,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                start_new_session=True,
            )
            try:
                _, err = proc.communicate(timeout=timeout_s)
                break
            except subprocess.TimeoutExpired:
                if attempt == 1:
                    raise VizError(
                        f"Chromium did not render {html} within {timeout_s} s (twice)"
                    ) from None
            finally:
                if proc.poll() is None:
                    _stop(proc)
        if not shot.is_file() or shot.stat().st_size == 0:
            tail = err.decode("utf-8", "replace").strip().splitlines()[-5:]
            raise VizError(
                f"Chromium wrote no screenshot of {html} (exit code {proc.returncode}): "
                + " | ".join(tail)
            )
        data = shot.read_bytes()
    return atomic_write_bytes(dest, data)
