<!-- A joint spring (stiffness, springref): in passive_force and rnea. -->
<mujoco><compiler angle="radian"/><worldbody><body name="b"><joint name="sprung" stiffness="5" springref="0.3"/>
  <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body></worldbody></mujoco>
