<!-- compiler meshdir, mesh collision geoms (OBJ and STL, off-centre so MuJoCo recentres them),
     mesh inertia from the mesh volume, mesh scale. -->
<mujoco model="meshdir">
  <compiler meshdir="meshes"/>
  <asset>
    <mesh name="prism" file="prism.obj"/>
    <mesh name="prism_stl" file="prism.stl" scale="1.5 1 1"/>
  </asset>
  <worldbody>
    <body name="holder" pos="0 0 0.5">
      <joint name="turn" axis="0 0 1"/>
      <geom type="mesh" mesh="prism" density="800"/>
      <body name="tool" pos="0.15 0 0" euler="0.3 0 0">
        <joint name="tilt" axis="1 0 0" range="-1 1"/>
        <geom type="mesh" mesh="prism_stl" pos="0.05 0 0" density="2000"/>
      </body>
    </body>
  </worldbody>
</mujoco>
