<!-- An include of a file that does not exist. -->
<mujoco><include file="no_such_file.xml"/>
  <worldbody><body name="b"><joint name="j"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body></worldbody></mujoco>
