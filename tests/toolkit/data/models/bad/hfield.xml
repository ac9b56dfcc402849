<!-- A height-field floor: no Coal shape here (ignore=("hfield",) leaves it out). -->
<mujoco><asset><hfield name="terrain" nrow="3" ncol="3" size="1 1 0.1 0.1"/></asset>
  <worldbody><geom name="ground" type="hfield" hfield="terrain"/>
    <body name="b" pos="0 0 0.5"><joint name="j"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body>
  </worldbody></mujoco>
