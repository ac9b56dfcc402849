<!-- compiler angle="degree" with eulerseq="zyx": body and geom orientations and joint ranges
     in degrees, axisangle, xyaxes and zaxis orientations. -->
<mujoco model="degrees">
  <compiler angle="degree" eulerseq="zyx"/>
  <worldbody>
    <body name="b1" pos="0 0 0.5" euler="30 20 10">
      <joint name="j1" axis="0 0 1" range="-90 90"/>
      <geom type="box" size="0.1 0.04 0.02" density="600"/>
      <body name="b2" pos="0.2 0 0" axisangle="1 1 0 45">
        <joint name="j2" axis="0 1 0" range="-45 120"/>
        <geom type="capsule" size="0.02 0.1" xyaxes="0 1 0 0 0 1" density="900"/>
        <body name="b3" pos="0 0 0.2" zaxis="1 0 1">
          <joint name="j3" type="slide" axis="0 0 1" range="-0.1 0.1"/>
          <geom type="cylinder" size="0.03 0.05" density="1500"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
