<!-- Joint ref on hinge and slide joints (qpos0 = ref: the body sits at its modelled pose when
     qpos = ref), an off-centre hinge anchor (joint pos) and several joints in one body. -->
<mujoco model="joint_ref">
  <compiler angle="radian"/>
  <worldbody>
    <body name="a" pos="0 0 1">
      <joint name="hinge_ref" axis="0 1 0" ref="0.7" pos="0.05 0 0"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/>
      <body name="b" pos="0.3 0 0">
        <joint name="slide_ref" type="slide" axis="1 0 0" ref="-0.1" range="-0.3 0.3"/>
        <joint name="twist" axis="1 0 0" ref="0.2" pos="0 0.02 0"/>
        <geom type="box" size="0.05 0.03 0.02" density="800"/>
      </body>
    </body>
  </worldbody>
</mujoco>
