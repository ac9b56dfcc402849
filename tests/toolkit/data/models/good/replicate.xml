<!-- <replicate>: three identical pendulums around the z axis (MuJoCo names them p0, p1, p2). -->
<mujoco model="replicate">
  <worldbody>
    <replicate count="3" euler="0 0 2.0944" sep="-">
      <body name="p" pos="0.3 0 1">
        <joint name="h" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.02" density="1000"/>
      </body>
    </replicate>
  </worldbody>
</mujoco>
