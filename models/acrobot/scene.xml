<!-- Acrobot of the swing-up benchmark (REFERENCE.md): two equal links, m = 0.5 kg, l = 0.5 m,
     centre of mass lc = 0.2 m from each link's joint, inertia I = 0.5 kg m^2 about the centre
     of mass, torque at the elbow only, |u| <= 10 N m. Angles from hanging down (hinge axes -y,
     q > 0 moves the link to +x), q2 relative to link 1. Numbers: see README.md. -->
<mujoco model="acrobot">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <worldbody>
    <light pos="0 -3 4" dir="0 1 -1"/>
    <body name="link1" pos="0 0 2">
      <joint name="shoulder" type="hinge" axis="0 -1 0"/>
      <inertial pos="0 0 -0.2" mass="0.5" diaginertia="0.5 0.5 0.5"/>
      <geom name="link1" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.02" density="0"
            contype="0" conaffinity="0" rgba="0.2 0.4 0.8 1"/>
      <body name="link2" pos="0 0 -0.5">
        <joint name="elbow" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 -0.2" mass="0.5" diaginertia="0.5 0.5 0.5"/>
        <geom name="link2" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.02" density="0"
              contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1"/>
        <site name="tip" pos="0 0 -0.5"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="elbow" joint="elbow" ctrllimited="true" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
