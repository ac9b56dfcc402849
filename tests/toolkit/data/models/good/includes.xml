<!-- Includes: materials, textures and default classes in an included file (Pinocchio's parser
     refuses this: "Cannot find material grid for geometry floor"), bodies in another. -->
<mujoco model="includes">
  <include file="assets/materials.xml"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1" material="grid"/>
    <include file="assets/arm.xml"/>
  </worldbody>
</mujoco>
