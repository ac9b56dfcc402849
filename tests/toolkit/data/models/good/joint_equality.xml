<!-- An equality constraint between two joints (a holonomic constraint). -->
<mujoco><worldbody><body name="a"><joint name="j1"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/>
  <body name="b" pos="0.3 0 0"><joint name="j2"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body></body></worldbody>
  <equality><joint name="mirror" joint1="j1" joint2="j2"/></equality></mujoco>
