<!-- An infinite body position. -->
<mujoco><worldbody><body name="far" pos="inf 0 0"><joint name="j"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body></worldbody></mujoco>
