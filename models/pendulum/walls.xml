<!-- Pendulum with soft walls (REFERENCE.md): point mass m = 0.1 kg at l = 0.5 m, joint damping
     0.01 N m s/rad, |u| <= 10 N m, vertical walls at x = +-0.1 m acting on the tip as one-sided
     springs of stiffness 1e5 N/m. theta = 0 hangs down; the tip is at x = l sin(theta).
     The walls are planes at +-(d + r_tip) so that contact starts when the tip centre reaches
     +-d; the wall stiffness is the custom number "wall_stiffness", and the tip-wall pairs'
     solref = -k * A0 (A0 = body_invweight0 of the pole, see README.md) makes MuJoCo's contact
     force k * penetration. Numbers: see README.md. -->
<mujoco model="pendulum_walls">
  <compiler angle="radian"/>
  <option timestep="0.0001" gravity="0 0 -9.81"/>
  <custom>
    <numeric name="wall_stiffness" data="100000"/>
  </custom>
  <worldbody>
    <light pos="0 -2 3" dir="0 1 -1"/>
    <geom name="wall_right" type="plane" pos="0.11 0 1" zaxis="-1 0 0" size="0.3 0.3 0.05"
          contype="0" conaffinity="0" rgba="0.6 0.6 0.7 0.4"/>
    <geom name="wall_left" type="plane" pos="-0.11 0 1" zaxis="1 0 0" size="0.3 0.3 0.05"
          contype="0" conaffinity="0" rgba="0.6 0.6 0.7 0.4"/>
    <body name="pole" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 -1 0" damping="0.01"/>
      <!-- point mass at the tip (1e-9 kg m^2: MuJoCo needs a positive inertia) -->
      <inertial pos="0 0 -0.5" mass="0.1" diaginertia="1e-9 1e-9 1e-9"/>
      <geom name="rod" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.005" density="0"
            contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1"/>
      <geom name="tip" type="sphere" pos="0 0 -0.5" size="0.01" density="0"
            contype="0" conaffinity="0" rgba="0.8 0.1 0.1 1"/>
      <site name="tip" pos="0 0 -0.5"/>
    </body>
  </worldbody>
  <contact>
    <pair name="tip_right" geom1="tip" geom2="wall_right" condim="1" solref="-333333.32 0"
          solimp="0.0001 0.0001 0.001 0.5 2"/>
    <pair name="tip_left" geom1="tip" geom2="wall_left" condim="1" solref="-333333.32 0"
          solimp="0.0001 0.0001 0.001 0.5 2"/>
  </contact>
  <actuator>
    <motor name="torque" joint="hinge" ctrllimited="true" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
