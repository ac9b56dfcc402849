<!-- Malformed XML: the body element is never closed. -->
<mujoco><worldbody><body name="b"><joint name="j"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></worldbody></mujoco>
