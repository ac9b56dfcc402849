<!-- A free-floating base with a ball-jointed limb (q/v conversions) and gravity off the z axis. -->
<mujoco model="free_ball">
  <option gravity="0.5 -1 -9.5"/>
  <worldbody>
    <body name="base" pos="0.1 0.2 0.3" quat="0.9 0.1 0.3 0.2">
      <freejoint name="root"/>
      <geom type="box" size="0.1 0.2 0.05" mass="2"/>
      <body name="limb" pos="0.1 0 0">
        <joint name="shoulder" type="ball" pos="0.02 0 0" damping="0.1"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03" mass="0.7"/>
      </body>
    </body>
  </worldbody>
</mujoco>
