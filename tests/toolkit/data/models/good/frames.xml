<!-- <frame> elements (nested, with childclass) holding bodies, geoms and sites. -->
<mujoco model="frames">
  <default><default class="f"><geom type="sphere" size="0.04" density="700"/></default></default>
  <worldbody>
    <frame pos="0.2 0 0.4" euler="0 0 0.5">
      <body name="root">
        <joint name="r" axis="0 0 1"/>
        <geom type="box" size="0.1 0.05 0.05" density="300"/>
        <frame pos="0.1 0 0" quat="0.9 0 0.3 0.1" childclass="f">
          <frame pos="0 0.05 0">
            <body name="child">
              <joint name="c" axis="1 0 0"/>
              <geom pos="0.05 0 0"/>
              <site name="tip" pos="0.1 0 0"/>
            </body>
          </frame>
          <geom pos="0 -0.05 0"/>
        </frame>
      </body>
    </frame>
  </worldbody>
</mujoco>
