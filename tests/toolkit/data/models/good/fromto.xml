<!-- fromto capsules and cylinders (placement and inertia from the segment), ellipsoid. -->
<mujoco model="fromto">
  <worldbody>
    <body name="l1" pos="0 0 1">
      <joint name="j1" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.3 0.1 -0.2" size="0.025" density="1000"/>
      <body name="l2" pos="0.3 0.1 -0.2">
        <joint name="j2" axis="1 0 0"/>
        <geom type="cylinder" fromto="0 0 0 0 0.2 0.1" size="0.03" density="2000"/>
        <geom type="ellipsoid" pos="0 0.2 0.1" size="0.05 0.03 0.02" density="3000"/>
      </body>
    </body>
  </worldbody>
</mujoco>
