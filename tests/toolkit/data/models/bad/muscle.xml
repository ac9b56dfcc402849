<!-- A muscle actuator (muscle gain and bias): not represented. -->
<mujoco><worldbody><body name="a"><joint name="j1" range="-1 1"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/>
  </body></worldbody>
  <tendon><fixed name="t"><joint joint="j1" coef="0.1"/></fixed></tendon>
  <actuator><muscle name="biceps" tendon="t"/></actuator></mujoco>
