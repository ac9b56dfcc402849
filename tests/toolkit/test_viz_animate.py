"""Animation HTML: rollout and ghost clips, flex tubes, markers; bad trajectories refused."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from toolkit.errors import DataError, FrameError
from toolkit.viz.animate import BodyTrajectory, Marker, write_animation_html
from toolkit.viz.session import read_html_commands

FPS = 30.0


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


def test_animation_html_contains_bodies_ghost_markers_and_clip_tracks_matching_the_input(
    scene, payload, tmp_path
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
    objects, clips = payload.objects(cmds), payload.clips(cmds)

    # the rollout moves the opaque bodies; the ghost is a translucent copy of what the plan names
    track = clips["/meshcat/scene/bodies/cube"]
    keys = track[".position"]["keys"]
    np.testing.assert_allclose([k["time"] for k in keys], t * FPS)
    np.testing.assert_allclose([k["value"] for k in keys], roll.positions["cube"], atol=1e-12)
    quat_xyzw = np.array([k["value"] for k in track[".quaternion"]["keys"]])
    np.testing.assert_allclose(quat_xyzw[:, [3, 0, 1, 2]], roll.quaternions["cube"], atol=1e-12)
    ghost = clips["/meshcat/scene/ghosts/plan/bodies/cube"]
    np.testing.assert_allclose([k["value"] for k in ghost[".position"]["keys"]], plan_pos)
    ghost_mat = payload.material(objects["/meshcat/scene/ghosts/plan/bodies/cube/cube_geom"])
    assert ghost_mat["transparent"] and ghost_mat["opacity"] == pytest.approx(0.35)
    assert not payload.material(objects["/meshcat/scene/bodies/cube/cube_geom"])["transparent"]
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


def test_trajectories_with_unknown_bodies_or_duplicate_names_are_refused(scene, tmp_path):
    t = np.linspace(0, 1, 5)
    with pytest.raises(FrameError, match="no_such_body"):
        write_animation_html(
            tmp_path / "x.html", scene, BodyTrajectory(t, {"no_such_body": np.zeros((5, 3))})
        )
    twice = [BodyTrajectory(t, {"cube": np.zeros((5, 3))}, name="a")] * 2
    with pytest.raises(DataError, match="unique"):
        write_animation_html(tmp_path / "x.html", scene, twice)
    with pytest.raises(DataError, match="ghost_opacity"):
        write_animation_html(tmp_path / "x.html", scene, twice[:1], ghost_opacity=2.0)
    assert not (tmp_path / "x.html").exists()


def test_a_legend_is_drawn_over_the_viewer_with_escaped_labels_and_its_colours():
    from toolkit.viz.animate import with_legend

    page = "<html><body><div id='viewer'></div></body></html>"
    out = with_legend(page, [("plan (ghost)", (0.5, 0.25, 1.0)), ("a < b", (0, 0, 0))], "key")
    assert out.index('id="legend"') < out.index("</body>")
    assert "background:rgb(128,64,255)" in out and "a &lt; b" in out and ">key<" in out
    assert out.replace(out[out.index('<div id="legend"') : out.index("</body>")], "") == page
