<!-- A spatial tendon (routed through sites): its length is not linear in q. -->
<mujoco><worldbody><site name="anchor" pos="0 0 0.5"/>
  <body name="a"><joint name="j1"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/>
  <site name="end" pos="0.3 0 0"/></body></worldbody>
  <tendon><spatial name="string"><site site="anchor"/><site site="end"/></spatial></tendon></mujoco>
