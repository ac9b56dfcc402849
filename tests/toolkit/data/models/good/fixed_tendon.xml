<!-- A fixed tendon coupling two joints (read as FixedTendon). -->
<mujoco><worldbody><body name="a"><joint name="j1"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/>
  <body name="b" pos="0.3 0 0"><joint name="j2"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body></body></worldbody>
  <tendon><fixed name="coupling"><joint joint="j1" coef="1"/><joint joint="j2" coef="-1"/></fixed>
  </tendon></mujoco>
