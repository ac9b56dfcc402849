<!-- Included by includes.xml inside <worldbody>: a two-link pendulum using the "link" class. -->
<mujoco>
  <body name="upper" pos="0 0 1" childclass="link">
    <joint name="shoulder" axis="0 1 0"/>
    <geom fromto="0 0 0 0 0 -0.4"/>
    <body name="lower" pos="0 0 -0.4">
      <joint name="elbow" axis="0 1 0" range="-2 2"/>
      <geom fromto="0 0 0 0.3 0 -0.3"/>
      <site name="tip" pos="0.3 0 -0.3"/>
    </body>
  </body>
</mujoco>
