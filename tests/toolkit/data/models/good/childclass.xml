<!-- Nested default classes, childclass on bodies, class overrides on single elements. -->
<mujoco model="childclass">
  <default>
    <joint type="hinge" axis="0 0 1" damping="0.05"/>
    <geom type="box" size="0.05 0.02 0.02" density="500"/>
    <default class="arm">
      <joint axis="0 1 0" armature="0.02" range="-1.5 1.5"/>
      <geom type="capsule" size="0.02 0.1" density="1200"/>
      <default class="heavy">
        <geom density="5000"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.3">
      <joint name="yaw"/>
      <geom/>
      <body name="a1" pos="0.1 0 0" childclass="arm">
        <joint name="pitch1"/>
        <geom pos="0.1 0 0" euler="0 1.5708 0"/>
        <body name="a2" pos="0.2 0 0">
          <joint name="pitch2" class="heavy"/>
          <geom class="heavy" pos="0.1 0 0" euler="0 1.5708 0"/>
          <site name="tip" pos="0.2 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
