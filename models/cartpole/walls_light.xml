<!-- Cart-pole, soft walls, the light set of REFERENCE.md (mp = 0.1 kg, mc = 1.0 kg,
     l = 0.5 m, walls at +-0.15 m, k = 10 N/m).
     theta = 0 hangs down, the hinge axis is -y so that the tip is at x + l sin(theta);
     the pole is a point mass at lc (1e-9 kg m^2: MuJoCo needs a positive
     inertia). Walls at +-d act on the tip (sphere of radius 0.02 m, planes at +-(d + 0.02)) as
     one-sided springs of stiffness "wall_stiffness" [N/m]: the pairs' solref = -k A0
     (A0 = body_invweight0 of the pole) with solimp 1e-4 gives force k * penetration.
     Numbers: see README.md. -->
<mujoco model="cartpole_walls_light">
  <compiler angle="radian"/>

  <option timestep="0.0002" integrator="RK4"/>

  <custom>
    <numeric name="wall_stiffness" data="10"/>
  </custom>

  <worldbody>
    <geom name="wall_right" size="1 0.3 0.05" pos="0.17 0 1" quat="0.707107 0 -0.707107 0" type="plane" contype="0" conaffinity="0" rgba="0.6 0.6 0.7 0.4"/>
    <geom name="wall_left" size="1 0.3 0.05" pos="-0.17 0 1" quat="0.707107 0 0.707107 0" type="plane" contype="0" conaffinity="0" rgba="0.6 0.6 0.7 0.4"/>
    <geom name="rail" size="0.005 1" pos="0 0 1" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" conaffinity="0" density="0"/>
    <body name="cartpole" pos="0 0 1">
      <body name="cart">
        <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        <joint name="slider" type="slide" axis="1 0 0"/>
        <geom name="cart" size="0.1 0.05 0.04" type="box" contype="0" conaffinity="0" rgba="0.2 0.4 0.8 1" density="0"/>
        <body name="pole">
          <inertial pos="0 0 -0.5" mass="0.1" diaginertia="1e-09 1e-09 1e-09"/>
          <joint name="hinge" axis="0 -1 0"/>
          <geom name="pole" size="0.01 0.25" pos="0 0 -0.25" type="capsule" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" density="0"/>
          <geom name="tip" size="0.02" pos="0 0 -0.5" contype="0" conaffinity="0" rgba="0.8 0.1 0.1 1" density="0"/>
          <site name="tip" pos="0 0 -0.5"/>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <pair geom1="wall_right" geom2="tip" name="tip_right" condim="1" solref="-33.333332 0" solimp="0.0001 0.0001"/>
    <pair geom1="wall_left" geom2="tip" name="tip_left" condim="1" solref="-33.333332 0" solimp="0.0001 0.0001"/>
  </contact>

  <actuator>
    <general name="push" joint="slider" ctrllimited="true" ctrlrange="-20 20"/>
  </actuator>
</mujoco>
