"""MJCF text preparation: the normalised text compiles to the same physics, paths resolve."""

import mujoco
import numpy as np
import pytest

from toolkit.errors import ModelError
from toolkit.robot.source import load_source

UNNAMED = """
<mujoco><compiler angle="degree"/><option gravity="0 0 -9.81"/><worldbody>
  <body pos="0 0 0.5" euler="0 10 0"><joint axis="0 1 0"/>
    <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/>
    <frame pos="0.3 0 0" euler="0 0 30">
      <body><joint type="slide" axis="1 0 0"/><joint axis="0 0 1"/>
        <geom type="sphere" size="0.05" pos="0.1 0 0" mass="0.3"/></body>
    </frame>
  </body>
  <body name="other" pos="1 0 0.2" quat="0.9 0 0.1 0.3"><joint type="ball"/>
    <geom type="box" size="0.1 0.1 0.1" density="500"/></body>
</worldbody></mujoco>"""

MESH = """
<mujoco><compiler meshdir="meshes"/><asset><mesh name="tet" file="tet.obj"/></asset>
<worldbody><body name="b"><joint name="j" axis="0 0 1"/><geom type="mesh" mesh="tet"/></body>
</worldbody></mujoco>"""


def world_poses(xml: str, qpos: np.ndarray) -> dict[str, np.ndarray]:
    """World position and rotation of every named MuJoCo body at a configuration."""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(m.nbody)]
    return {n: np.r_[d.xpos[b], d.xmat[b]] for b, n in enumerate(names) if n}, m


def test_unnamed_bodies_and_joints_get_unique_names_and_the_same_physics():
    src = load_source(UNNAMED)
    m0 = mujoco.MjModel.from_xml_string(UNNAMED)
    m1 = mujoco.MjModel.from_xml_string(src.xml)
    names = [mujoco.mj_id2name(m1, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m1.njnt)]
    assert all(names) and len(set(names)) == m1.njnt == 4
    assert all(mujoco.mj_id2name(m1, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m1.nbody))
    for field in ("body_mass", "body_pos", "body_quat", "body_inertia", "jnt_axis", "qpos0"):
        np.testing.assert_array_equal(getattr(m1, field), getattr(m0, field), err_msg=field)


def test_asset_paths_of_a_string_resolve_against_its_base_dir_from_anywhere(tmp_path, monkeypatch):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tet.obj").write_text(
        "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    src = load_source(MESH, base_dir=tmp_path)
    monkeypatch.chdir(elsewhere)
    m = mujoco.MjModel.from_xml_string(src.xml)
    assert m.nmeshvert == 4 and src.base_dir == tmp_path.resolve() and src.path is None
    (tmp_path / "robot.xml").write_text(MESH)
    assert load_source(tmp_path / "robot.xml").path == tmp_path / "robot.xml"


@pytest.mark.parametrize(
    "source, words",
    [
        ("<mujoco><worldbody>", "not valid XML"),
        ("<robot name='r'/>", "not MJCF"),
        ("/no/such/model.xml", "not found"),
    ],
)
def test_missing_files_and_text_that_is_not_mjcf_are_refused(source, words):
    with pytest.raises(ModelError, match=words):
        load_source(source)
