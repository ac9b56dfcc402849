<!-- Springs, dry friction, fixed tendons, equalities and actuators together (toolkit.robot.elements). -->
<mujoco model="couplings">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 -9.81"/>
  <default><joint damping="0.05" armature="0.01"/><geom density="800"/></default>
  <worldbody>
    <body name="upper" pos="0 0 1">
      <joint name="shoulder" axis="0 1 0" stiffness="3" springref="0.4" frictionloss="0.2" range="-2 2"/>
      <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.03"/>
      <body name="lower" pos="0.4 0 0">
        <joint name="elbow" axis="0 1 0" stiffness="1.5" springref="-0.2"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.025"/>
        <site name="tip" pos="0.3 0 0"/>
        <body name="finger_a" pos="0.3 0.02 0">
          <joint name="slide_a" type="slide" axis="0 1 0" range="0 0.04" stiffness="20" frictionloss="0.5"/>
          <geom type="box" size="0.01 0.01 0.03"/>
        </body>
        <body name="finger_b" pos="0.3 -0.02 0">
          <joint name="slide_b" type="slide" axis="0 -1 0" range="0 0.04" actuatorfrcrange="-0.3 0.3"/>
          <geom type="box" size="0.01 0.01 0.03"/>
        </body>
      </body>
    </body>
    <body name="cart" pos="0.5 0 0.5">
      <joint name="rail" type="slide" axis="1 0 0" stiffness="2" springref="0.1"/>
      <geom type="box" size="0.05 0.05 0.05"/>
      <body name="pole" pos="0 0 0.05">
        <joint name="hinge" axis="0 1 0" ref="0.3"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.4" size="0.02"/>
        <site name="pole_top" pos="0 0 0.4"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="split" stiffness="40" springlength="0.01 0.03" damping="0.3" range="0 0.08">
      <joint joint="slide_a" coef="0.5"/><joint joint="slide_b" coef="0.5"/>
    </fixed>
    <fixed name="differential" frictionloss="0.1" damping="0.1">
      <joint joint="shoulder" coef="1"/><joint joint="elbow" coef="-0.5"/>
    </fixed>
    <fixed name="rail_pole"><joint joint="rail" coef="2"/><joint joint="hinge" coef="0.3"/></fixed>
  </tendon>
  <equality>
    <joint name="mirror" joint1="slide_a" joint2="slide_b" polycoef="0 1 0 0 0"/>
    <joint name="cubic" joint1="hinge" joint2="elbow" polycoef="0.1 0.5 0.2 -0.3 0.05"/>
    <tendon name="ten_eq" tendon1="rail_pole" tendon2="differential" polycoef="0 0.7 0.1 0 0"/>
    <joint name="held" joint1="rail" polycoef="0.05 0 0 0 0" active="false"/>
    <connect name="pin" body1="pole" body2="lower" anchor="0 0 0.4"/>
    <weld name="glue" body1="pole" body2="upper" relpose="0.1 0 0.2 0.9 0.1 0.3 0.2" torquescale="2"/>
    <connect name="sites" site1="tip" site2="pole_top"/>
    <weld name="site_weld" site1="tip" site2="pole_top"/>
  </equality>
  <actuator>
    <motor name="torque" joint="shoulder" gear="2" ctrlrange="-1 1"/>
    <position name="servo" joint="elbow" kp="30" kv="2" forcerange="-5 5"/>
    <velocity name="drive" joint="rail" kv="4" ctrlrange="-0.5 0.5"/>
    <general name="grip" tendon="split" gainprm="80" biastype="affine" biasprm="0 -80 -4" ctrlrange="0 0.04" forcerange="-20 20"/>
    <general name="affine" joint="hinge" gaintype="affine" gainprm="3 0.5 0.2" biastype="affine" biasprm="0.1 -1 -0.3"/>
    <motor name="limited" joint="slide_b" gear="0.5"/>
  </actuator>
</mujoco>
