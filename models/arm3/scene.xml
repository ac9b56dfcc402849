<!-- Planar 3-link arm moving in the horizontal plane (z up), torque-controlled.

     The three hinge axes are vertical (along z), so gravity (-z) produces no joint torque and
     the arm moves in the plane z = 0.1 m. Links are capsules along the local x axis, lengths
     0.4 / 0.35 / 0.25 m, masses 1.0 / 0.8 / 0.5 kg (given on the geoms: the toolkit copies
     MuJoCo's inertias into Pinocchio). Joint damping 0.05 N m s/rad and armature
     0.002 kg m^2 on every joint (the toolkit's rnea includes both). Motors apply the joint
     torques directly (gear 1, |tau| <= 10 N m). Site "ee" is the end-effector at the tip.
     The arm's geoms have contype 1, conaffinity 0: they never touch each other or the base,
     but they do touch any geom with the default conaffinity 1 (obstacles a task adds). -->
<mujoco model="arm3">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <default>
    <joint type="hinge" axis="0 0 1" damping="0.05" armature="0.002"/>
    <geom type="capsule" size="0.03" rgba="0.3 0.5 0.8 1" contype="1" conaffinity="0"/>
    <motor ctrlrange="-10 10" gear="1"/>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.9 0.9 0.9 1"/>
    <body name="base" pos="0 0 0.1">
      <geom name="base" type="cylinder" size="0.05 0.05" rgba="0.2 0.2 0.2 1" mass="2"/>
      <body name="link1">
        <joint name="j1" range="-3.14159 3.14159"/>
        <geom name="link1" fromto="0 0 0 0.4 0 0" mass="1.0"/>
        <body name="link2" pos="0.4 0 0">
          <joint name="j2" range="-2.6 2.6"/>
          <geom name="link2" fromto="0 0 0 0.35 0 0" mass="0.8"/>
          <body name="link3" pos="0.35 0 0">
            <joint name="j3" range="-2.6 2.6"/>
            <geom name="link3" fromto="0 0 0 0.25 0 0" mass="0.5"/>
            <site name="ee" pos="0.25 0 0" size="0.01"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1"/>
    <motor name="m2" joint="j2"/>
    <motor name="m3" joint="j3"/>
  </actuator>
</mujoco>
