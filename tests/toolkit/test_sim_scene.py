"""toolkit.sim.scene: MjSpec edits (boxes, friction) seen in the compiled model, and errors."""

import mujoco
import numpy as np
import pytest

from toolkit.errors import ModelError
from toolkit.sim.scene import (
    add_box,
    compile_spec,
    geom_id,
    load_spec,
    set_pair_friction,
    set_sliding_friction,
)

XML = """
<mujoco>
  <default>
    <default class="wall"><geom rgba="1 0 0 1" friction="0.7 0.01 0.001"/></default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="b"><freejoint/><geom name="ball" type="sphere" size="0.05"/></body>
  </worldbody>
  <contact>
    <pair name="touch" geom1="ball" geom2="floor" friction="0.3 0.3 0.01 0.001 0.001"/>
  </contact>
</mujoco>
"""


@pytest.fixture()
def spec(tmp_path):
    (tmp_path / "s.xml").write_text(XML)
    return load_spec(tmp_path / "s.xml")


def test_an_added_box_has_its_size_pose_and_default_class_in_the_compiled_model(spec):
    add_box(spec, "wall_0", [0.1, 0.2, 0.3], [0.5, -0.1, 0.3], yaw=0.4, default="wall")
    m = compile_spec(spec)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    g = geom_id(m, "wall_0")
    assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(m.geom_size[g], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(d.geom_xpos[g], [0.5, -0.1, 0.3])
    R = d.geom_xmat[g].reshape(3, 3)
    assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(0.4)
    assert m.geom_friction[g, 0] == pytest.approx(0.7)  # from the class


def test_friction_edits_reach_the_pair_and_the_geoms(spec):
    set_pair_friction(spec, "touch", 0.55)
    set_sliding_friction([spec.geom("ball"), spec.geom("floor")], 0.9)
    m = compile_spec(spec)
    pair = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PAIR, "touch")
    np.testing.assert_allclose(m.pair_friction[pair, :3], [0.55, 0.55, 0.01])
    assert m.geom_friction[geom_id(m, "ball"), 0] == pytest.approx(0.9)
    assert m.geom_friction[geom_id(m, "floor"), 1] == pytest.approx(0.005)  # untouched


def test_bad_files_names_and_values_raise_model_errors(spec, tmp_path):
    with pytest.raises(ModelError, match="does not exist"):
        load_spec(tmp_path / "missing.xml")
    (tmp_path / "bad.xml").write_text("<mujoco><worldbody><geom type='nope'/></worldbody></mujoco>")
    with pytest.raises(ModelError, match="cannot parse"):
        load_spec(tmp_path / "bad.xml")
    with pytest.raises(ModelError, match="no contact pair"):
        set_pair_friction(spec, "other", 0.5)
    with pytest.raises(ModelError, match="positive"):
        set_pair_friction(spec, "touch", -1.0)
    with pytest.raises(ModelError, match="positive"):
        set_sliding_friction([spec.geom("ball")], float("nan"))
    with pytest.raises(ModelError, match="default class"):
        add_box(spec, "w", [0.1] * 3, [0.0] * 3, default="nope")
    with pytest.raises(ModelError, match="no geom"):
        geom_id(compile_spec(spec), "nope")
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="missing")
    with pytest.raises(ModelError, match="cannot compile"):
        compile_spec(spec)
