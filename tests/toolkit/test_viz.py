"""Tests of toolkit.viz: meshcat scene content, animation HTML payload, plots, atomic writes."""

from __future__ import annotations

import io
import os
import socket
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from toolkit.errors import DataError, FrameError, ToolkitError
from toolkit.viz.animate import BodyTrajectory, Marker, write_animation_html
from toolkit.viz.common import VizError, atomic_write, rgb_to_int
from toolkit.viz.plots import plot_time_series, save_figure, time_series_figure
from toolkit.viz.scene import load_scene
from toolkit.viz.session import (
    meshcat_session,
    read_html_commands,
    render_html_to_png,
    static_html,
)

DATA = Path(__file__).parent / "data"
SCENE_XML = DATA / "viz_scene.xml"
FPS = 30.0


@pytest.fixture(scope="module")
def scene():
    return load_scene(SCENE_XML)


def _objects(cmds):
    return {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}


def _transforms(cmds):
    out = {}
    for c in cmds:
        if c["type"] == "set_transform":
            out[c["path"]] = np.array(c["matrix"]).reshape(4, 4).T  # three.js is column-major
    return out


def _clips(cmds):
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1
    return {a["path"]: {t["name"]: t for t in a["clip"]["tracks"]} for a in anims[0]["animations"]}


def _geometry(obj):
    (geom,) = obj["geometries"]
    return geom


def _vertices(geom):
    arr = geom["data"]["attributes"]["position"]["array"]
    return np.frombuffer(arr.data, dtype=np.float32).reshape(-1, 3)


def _material(obj):
    (mat,) = obj["materials"]
    return mat


def _rollout(scene, t):
    """Configurations moving the cube (x, yaw) and the cable (x of every vertex)."""
    m = scene.model
    q = np.tile(m.qpos0, (len(t), 1))
    q[:, 0] = 0.3 * t / t[-1]
    th = 1.2 * t / t[-1]
    q[:, 3:7] = np.column_stack([np.cos(th / 2), 0 * t, 0 * t, np.sin(th / 2)])
    for j in range(m.njnt):
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.jnt_bodyid[j])
        if body.startswith("cable") and abs(m.jnt_axis[j][0]) > 0.5:
            q[:, m.jnt_qposadr[j]] += 0.2 * t / t[-1]
    return q


def test_scene_from_small_mjcf_has_one_object_per_visible_geom_with_the_models_sizes(
    scene, tmp_path
):
    html = write_animation_html(tmp_path / "scene.html", scene)
    cmds = read_html_commands(html)
    objects, transforms = _objects(cmds), _transforms(cmds)
    m = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    visible = [g for g in range(m.ngeom) if m.geom_group[g] <= 2]
    assert len(visible) == m.ngeom - 1  # the group-3 sphere is hidden, as in MuJoCo's viewer
    geom_paths = [p for p in objects if "/bodies/" in p and not p.endswith("_vertex")]
    assert len(geom_paths) == len(visible)
    assert not any(p.endswith("/hidden") for p in objects)
    for g in visible:
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g])
        path = f"/meshcat/scene/bodies/{body}/{name}"
        geom, size = _geometry(objects[path]), m.geom_size[g]
        kind = int(m.geom_type[g])
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            assert geom["type"] == "BoxGeometry"
            np.testing.assert_allclose([geom["width"], geom["height"], geom["depth"]], 2 * size)
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            assert geom["type"] == "SphereGeometry" and geom["radius"] == pytest.approx(size[0])
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            assert geom["type"] == "CylinderGeometry"
            assert geom["radiusTop"] == geom["radiusBottom"] == pytest.approx(size[0])
            assert geom["height"] == pytest.approx(2 * size[1])
            # three.js cylinders run along y: the intrinsic matrix must map y onto MuJoCo's z
            intrinsic = np.array(objects[path]["object"]["matrix"]).reshape(4, 4).T
            np.testing.assert_allclose(np.abs(intrinsic[:3, 1]), [0, 0, 1], atol=1e-12)
        elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            intrinsic = np.array(objects[path]["object"]["matrix"]).reshape(4, 4)
            assert geom["radius"] == 1.0
            np.testing.assert_allclose(np.diag(intrinsic)[:3], size)
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            v = _vertices(geom)
            r, h = size[0], size[1]
            np.testing.assert_allclose(v.min(0), [-r, -r, -h - r], atol=1e-3)
            np.testing.assert_allclose(v.max(0), [r, r, h + r], atol=1e-3)
        elif kind == mujoco.mjtGeom.mjGEOM_MESH:
            mid = m.geom_dataid[g]
            va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
            np.testing.assert_allclose(_vertices(geom), m.mesh_vert[va : va + vn], atol=1e-6)
        elif kind == mujoco.mjtGeom.mjGEOM_PLANE:
            assert geom["type"] == "BoxGeometry" and geom["depth"] == pytest.approx(1e-3)
            top = transforms[path][2, 3] + geom["depth"] / 2
            assert top == pytest.approx(m.geom_pos[g][2])
        else:
            pytest.fail(f"unexpected geom type {kind}")
        # geom pose in its body frame, and the MuJoCo colour (a material's when it has one)
        if kind != mujoco.mjtGeom.mjGEOM_PLANE:
            np.testing.assert_allclose(transforms[path][:3, 3], m.geom_pos[g], atol=1e-12)
        rgba = m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]
        assert _material(objects[path])["color"] == rgb_to_int(rgba)
    d = mujoco.MjData(m)
    mujoco.mj_fwdPosition(m, d)
    cube = transforms["/meshcat/scene/bodies/cube"]
    np.testing.assert_allclose(cube[:3, 3], d.xpos[m.body("cube").id])
    # every flex edge is a tube whose length is the distance between its two vertices
    f_edges = m.flex_edge[m.flex_edgeadr[0] : m.flex_edgeadr[0] + m.flex_edgenum[0]]
    verts = d.flexvert_xpos[m.flex_vertadr[0] : m.flex_vertadr[0] + m.flex_vertnum[0]]
    for e, (a, b) in enumerate(f_edges):
        tube = transforms[f"/meshcat/scene/flex/cable/seg{e}"]
        np.testing.assert_allclose(tube[:3, 3], (verts[a] + verts[b]) / 2, atol=1e-12)
        np.testing.assert_allclose(tube[:3, 1], verts[b] - verts[a], atol=1e-12)


def test_animation_html_contains_bodies_ghost_markers_and_clip_tracks_matching_the_input(
    scene, tmp_path
):
    t = np.linspace(0.0, 2.0, 21)
    q = _rollout(scene, t)
    roll = BodyTrajectory.from_qpos(scene, t, q)
    plan_pos = roll.positions["cube"] + [0.0, 0.05, 0.0]
    plan = BodyTrajectory(t, {"cube": plan_pos}, {"cube": roll.quaternions["cube"]}, "plan")
    contact = np.stack([plan_pos + [-0.05, 0, 0]], 1)
    contact[5:8] = np.nan  # no contact for a while
    markers = [
        Marker("contact", contact, times=t, radius=0.01),
        Marker("polyline", np.array([[0, 0, 0.2], [0.1, 0, 0.2], [0.1, 0.1, 0.25]]), kind="line"),
    ]
    html = write_animation_html(tmp_path / "anim.html", scene, [roll, plan], markers)
    cmds = read_html_commands(html)
    objects, clips = _objects(cmds), _clips(cmds)

    # the rollout moves the opaque bodies; the ghost is a translucent copy of what the plan names
    track = clips["/meshcat/scene/bodies/cube"]
    keys = track[".position"]["keys"]
    np.testing.assert_allclose([k["time"] for k in keys], t * FPS)
    np.testing.assert_allclose([k["value"] for k in keys], roll.positions["cube"], atol=1e-12)
    quat_xyzw = np.array([k["value"] for k in track[".quaternion"]["keys"]])
    np.testing.assert_allclose(quat_xyzw[:, [3, 0, 1, 2]], roll.quaternions["cube"], atol=1e-12)
    ghost = clips["/meshcat/scene/ghosts/plan/bodies/cube"]
    np.testing.assert_allclose([k["value"] for k in ghost[".position"]["keys"]], plan_pos)
    ghost_mat = _material(objects["/meshcat/scene/ghosts/plan/bodies/cube/cube_geom"])
    assert ghost_mat["transparent"] and ghost_mat["opacity"] == pytest.approx(0.35)
    assert not _material(objects["/meshcat/scene/bodies/cube/cube_geom"])["transparent"]
    assert not any(p.startswith("/meshcat/scene/ghosts/plan/bodies/tool") for p in objects)

    # flex tubes follow MuJoCo's own flex vertex positions at every sample
    m, d = scene.model, mujoco.MjData(scene.model)
    va, vn = m.flex_vertadr[0], m.flex_vertnum[0]
    a, b = m.flex_edge[m.flex_edgeadr[0]]
    seg = clips["/meshcat/scene/flex/cable/seg0"]
    for k in (0, 10, 20):
        d.qpos[:] = q[k]
        mujoco.mj_fwdPosition(m, d)
        v = d.flexvert_xpos[va : va + vn]
        np.testing.assert_allclose(seg[".position"]["keys"][k]["value"], (v[a] + v[b]) / 2)
        length = np.linalg.norm(v[b] - v[a])
        assert seg[".scale"]["keys"][k]["value"][1] == pytest.approx(length)

    # markers: the animated point hides while NaN, the polyline has one tube per segment
    pt = clips["/meshcat/scene/markers/contact/p0"]
    visible = [k["value"] for k in pt[".visible"]["keys"]]
    assert visible == [not (5 <= k < 8) for k in range(len(t))]
    assert "/meshcat/scene/markers/contact/p0/sphere" in objects
    assert {p for p in objects if p.startswith("/meshcat/scene/markers/polyline/")} == {
        "/meshcat/scene/markers/polyline/seg0/tube",
        "/meshcat/scene/markers/polyline/seg1/tube",
    }
    # the whole viewer is inline: no network needed to open the file
    text = Path(html).read_text()
    assert "MeshCat.Viewer" in text and "http://" not in text.split("<script>")[0]


def test_trajectories_with_unknown_bodies_or_bad_shapes_are_refused(scene, tmp_path):
    t = np.linspace(0, 1, 5)
    with pytest.raises(FrameError, match="no_such_body"):
        write_animation_html(
            tmp_path / "x.html", scene, BodyTrajectory(t, {"no_such_body": np.zeros((5, 3))})
        )
    with pytest.raises(DataError, match=r"\(5, 3\)"):
        BodyTrajectory(t, {"cube": np.zeros((4, 3))})
    with pytest.raises(DataError, match="non-decreasing"):
        BodyTrajectory(t[::-1], {"cube": np.zeros((5, 3))})
    with pytest.raises(DataError):
        Marker("m", np.zeros((5, 3)), times=np.arange(4.0))
    assert not (tmp_path / "x.html").exists()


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


def test_failed_writes_leave_no_partial_file_and_keep_the_old_one(tmp_path):
    dest = tmp_path / "out.bin"

    def broken(f):
        f.write(b"partial")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(dest, broken)
    assert list(tmp_path.iterdir()) == []
    dest.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        atomic_write(dest, broken)
    assert dest.read_bytes() == b"old" and list(tmp_path.iterdir()) == [dest]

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
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png", "out.bin"]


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
