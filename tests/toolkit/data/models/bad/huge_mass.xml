<!-- An absurd mass (1e30 kg) that MuJoCo compiles. -->
<mujoco><worldbody><body name="heavy"><joint name="j"/>
  <inertial pos="0 0 0" mass="1e30" diaginertia="1 1 1"/></body></worldbody></mujoco>
