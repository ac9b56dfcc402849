<mujoco model="viz_test">
  <!-- Small scene for tests/toolkit/test_viz.py: one geom of every drawable type, a flex cable. -->
  <asset>
    <mesh name="tetra" vertex="0 0 0  0.06 0 0  0 0.06 0  0 0 0.06"/>
    <material name="red" rgba="0.8 0.1 0.1 1"/>
  </asset>
  <worldbody>
    <light pos="0 0 2"/>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.85 0.85 0.8 1"/>
    <geom name="table" type="box" size="0.4 0.3 0.02" pos="0 0 0.02" rgba="0.55 0.4 0.25 1"/>
    <geom name="obstacle" type="box" size="0.05 0.05 0.04" pos="0.25 0.15 0.08" rgba="0.3 0.3 0.3 1"/>
    <geom name="hidden" type="sphere" size="0.5" group="3"/>
    <body name="cube" pos="0 0 0.085">
      <freejoint/>
      <geom name="cube_geom" type="box" size="0.045 0.045 0.045" material="red"/>
    </body>
    <body name="tool" pos="-0.1 0 0.085">
      <joint name="px" type="slide" axis="1 0 0"/>
      <joint name="py" type="slide" axis="0 1 0"/>
      <geom name="tool_cyl" type="cylinder" size="0.01 0.04" rgba="0.1 0.3 0.9 1"/>
      <geom name="tool_tip" type="sphere" size="0.012" pos="0 0 -0.03" rgba="0.9 0.9 0.1 1"/>
    </body>
    <body name="misc" pos="0.2 -0.15 0.1">
      <geom name="cap" type="capsule" size="0.02 0.05" euler="0 90 0" rgba="0.2 0.7 0.2 1"/>
      <geom name="ell" type="ellipsoid" size="0.03 0.02 0.01" pos="0 0.08 0" rgba="0.7 0.2 0.7 1"/>
      <geom name="tet" type="mesh" mesh="tetra" pos="0.08 0 0" rgba="0.2 0.7 0.7 1"/>
    </body>
    <flexcomp name="cable" type="circle" count="24 1 1" spacing="0.025 1 1" dim="1" radius="0.006"
              dof="2d" pos="-0.2 0.15 0.1" rgba="0.1 0.1 0.1 1">
      <edge equality="true"/>
    </flexcomp>
  </worldbody>
</mujoco>
