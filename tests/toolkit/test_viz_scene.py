"""Scenes from MJCF: one meshcat object per visible geom, with MuJoCo's sizes, poses, colours."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from toolkit.viz.animate import write_animation_html
from toolkit.viz.common import rgb_to_int
from toolkit.viz.session import read_html_commands

SCENE_XML = Path(__file__).parent / "data" / "viz_scene.xml"


def test_scene_from_small_mjcf_has_one_object_per_visible_geom_with_the_models_sizes(
    scene, payload, tmp_path
):
    html = write_animation_html(tmp_path / "scene.html", scene)
    cmds = read_html_commands(html)
    objects, transforms = payload.objects(cmds), payload.transforms(cmds)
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
        geom, size = payload.geometry(objects[path]), m.geom_size[g]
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
            v = payload.vertices(geom)
            r, h = size[0], size[1]
            np.testing.assert_allclose(v.min(0), [-r, -r, -h - r], atol=1e-3)
            np.testing.assert_allclose(v.max(0), [r, r, h + r], atol=1e-3)
        elif kind == mujoco.mjtGeom.mjGEOM_MESH:
            mid = m.geom_dataid[g]
            va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
            np.testing.assert_allclose(payload.vertices(geom), m.mesh_vert[va : va + vn], atol=1e-6)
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
        assert payload.material(objects[path])["color"] == rgb_to_int(rgba)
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
