<!-- A full inertia whose products exceed its moments (not positive definite). -->
<mujoco><worldbody><body name="bad_inertia"><joint name="j"/>
  <inertial pos="0 0 0" mass="1" fullinertia="1 1 1 2 0 0"/></body></worldbody></mujoco>
