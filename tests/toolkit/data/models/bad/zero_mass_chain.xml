<!-- A moving chain of bodies without mass or inertia. -->
<mujoco><worldbody><body name="ghost1"><joint name="j1"/>
  <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
  <body name="ghost2" pos="0.3 0 0"><joint name="j2"/>
    <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/></body></body></worldbody></mujoco>
