<!-- Disable flags: no gravity and no joint damping applied (the robot model follows MuJoCo). -->
<mujoco model="flags">
  <option><flag gravity="disable" damper="disable"/></option>
  <worldbody>
    <body name="arm" pos="0 0 1">
      <joint name="shoulder" axis="0 1 0" damping="3"/>
      <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.03" density="1000"/>
    </body>
  </worldbody>
</mujoco>
