<!-- Cart-pole, swing-up benchmark of REFERENCE.md (mc = 1 kg, mp = 1 kg, l = 0.75 m,
     |u| <= 20 N).
     theta = 0 hangs down, the hinge axis is -y so that the tip is at x + l sin(theta);
     the pole is a point mass at lc (1e-9 kg m^2: MuJoCo needs a positive
     inertia). Numbers: see README.md. -->
<mujoco model="cartpole">
  <compiler angle="radian"/>

  <option timestep="0.001" integrator="RK4"/>

  <worldbody>
    <geom name="rail" size="0.005 1" pos="0 0 1" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" conaffinity="0" density="0"/>
    <body name="cartpole" pos="0 0 1">
      <body name="cart">
        <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        <joint name="slider" type="slide" axis="1 0 0"/>
        <geom name="cart" size="0.1 0.05 0.04" type="box" contype="0" conaffinity="0" rgba="0.2 0.4 0.8 1" density="0"/>
        <body name="pole">
          <inertial pos="0 0 -0.75" mass="1" diaginertia="1e-09 1e-09 1e-09"/>
          <joint name="hinge" axis="0 -1 0"/>
          <geom name="pole" size="0.01 0.375" pos="0 0 -0.375" type="capsule" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" density="0"/>
          <geom name="tip" size="0.02" pos="0 0 -0.75" contype="0" conaffinity="0" rgba="0.8 0.1 0.1 1" density="0"/>
          <site name="tip" pos="0 0 -0.75"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="push" joint="slider" ctrllimited="true" ctrlrange="-20 20"/>
  </actuator>
</mujoco>
