<!-- Included by includes.xml: textures, materials and a default class live here. -->
<mujoco>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="64" height="64"
             rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"/>
    <material name="grid" texture="grid" texrepeat="4 4"/>
    <material name="arm" rgba="0.8 0.4 0.2 1"/>
  </asset>
  <default>
    <default class="link">
      <geom type="capsule" size="0.03" material="arm" density="900"/>
      <joint damping="0.1" armature="0.01"/>
    </default>
  </default>
</mujoco>
