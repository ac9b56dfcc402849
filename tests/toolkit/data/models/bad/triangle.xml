<!-- Principal moments 1, 1, 3 violate the triangle inequality A + B >= C. -->
<mujoco><worldbody><body name="flat"><joint name="j"/>
  <inertial pos="0 0 0" mass="1" diaginertia="1 1 3"/></body></worldbody></mujoco>
