<!-- A mesh asset whose file does not exist. -->
<mujoco><asset><mesh name="ghost" file="ghost.stl"/></asset>
  <worldbody><body name="b"><joint name="j"/><geom type="mesh" mesh="ghost"/></body></worldbody>
</mujoco>
