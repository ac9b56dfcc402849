<!-- A spring on a ball joint (quaternion spring): not represented. -->
<mujoco><worldbody><body name="b"><joint name="swivel" type="ball" stiffness="2"/>
  <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body></worldbody></mujoco>
