<!-- Pendulum of the swing-up benchmark (REFERENCE.md): point mass m = 1 kg at l = 1 m,
     joint damping 0.01 N m s/rad, |u| <= 10 N m. theta = 0 hangs down; the tip is at
     x = l sin(theta) (hinge axis -y). Numbers: see README.md. -->
<mujoco model="pendulum">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <worldbody>
    <light pos="0 -2 3" dir="0 1 -1"/>
    <body name="pole" pos="0 0 1.5">
      <joint name="hinge" type="hinge" axis="0 -1 0" damping="0.01"/>
      <!-- point mass at the tip: MuJoCo needs a positive inertia, 1e-9 kg m^2 is negligible
           against m l^2 = 1 kg m^2 -->
      <inertial pos="0 0 -1" mass="1" diaginertia="1e-9 1e-9 1e-9"/>
      <geom name="rod" type="capsule" fromto="0 0 0 0 0 -1" size="0.01" density="0"
            contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1"/>
      <geom name="tip" type="sphere" pos="0 0 -1" size="0.04" density="0"
            contype="0" conaffinity="0" rgba="0.8 0.1 0.1 1"/>
      <site name="tip" pos="0 0 -1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="torque" joint="hinge" ctrllimited="true" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
