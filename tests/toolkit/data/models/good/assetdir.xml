<!-- compiler assetdir (meshes and textures from one directory) and autolimits. -->
<mujoco model="assetdir">
  <compiler assetdir="meshes" autolimits="true"/>
  <asset><mesh name="prism" file="prism.stl"/></asset>
  <worldbody>
    <body name="slider" pos="0 0 0.1">
      <joint name="x" type="slide" axis="1 0 0" range="-0.5 0.5"/>
      <geom type="mesh" mesh="prism" mass="0.3"/>
    </body>
  </worldbody>
</mujoco>
