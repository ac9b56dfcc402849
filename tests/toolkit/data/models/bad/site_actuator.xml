<!-- An actuator with a site transmission (not a joint). -->
<mujoco><worldbody><body name="a"><joint name="j1"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/><site name="s" pos="0.3 0 0"/>
  </body></worldbody>
  <actuator><motor name="push" site="s" gear="1 0 0 0 0 0"/></actuator></mujoco>
