<!-- Pusher-slider world: the single source of the slider's size, mass, support and friction.

The planner (tasks/pushing/) reads every physical number from this file through
tasks/pushing/model.py, and adds its obstacles through mujoco.MjSpec, so the planner and
MuJoCo always see the same world (see README.md next to this file).

Modelling choices (see /work/shared/REFERENCE.md, "Pushing in MuJoCo 4"):
- the slider moves in the plane (slide x, y, z and a yaw hinge: it cannot tip), so the load is
  shared equally by its support points whatever the push height;
- it rests on a 5 x 5 grid of small spheres (condim 3, no torsional friction), each on its own
  sprung leg (slide z, 500 N/m): the springs fix how the load is shared (equally), which MuJoCo's
  solver otherwise picks itself, shifting load outward to resist rotation (torque 1.46x the
  Coulomb value with rigid spheres, 1.00x with legs); the limit surface of this support has
  c = mean distance of the spheres to the centre (0.0337 m); slider mass = box + legs = 1.05 kg;
- the pusher is a sphere at push height (one steady contact, no flicker) on x/y slide joints
  driven by PD position + velocity actuators; a cylinder above it is visual only;
- pusher-slider friction is set on an explicit contact pair (MuJoCo mixes geom friction by
  maximum), with a stiff solref; the rollout keeps the pair's vertical tangent frictionless.
-->
<mujoco model="pusher_slider">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" cone="elliptic" integrator="implicitfast" impratio="1"/>

  <visual>
    <global offwidth="960" offheight="720"/>
  </visual>

  <default>
    <default class="support">
      <joint type="slide" axis="0 0 1" stiffness="500" damping="3" springref="0"/>
      <geom type="sphere" size="0.002" pos="0 0 0.002" mass="0.004" contype="1" conaffinity="0"
            condim="3" friction="0.35 0.005 0.0001" solref="0.005 1" rgba="0.2 0.2 0.2 1"
            group="3"/>
    </default>
    <default class="obstacle">
      <geom type="box" contype="2" conaffinity="2" condim="3" friction="0.35 0.005 0.0001"
            rgba="0.75 0.25 0.2 1"/>
    </default>
    <default class="pusher_axis">
      <joint type="slide" damping="0" armature="0.001"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0.3 -0.3 1.5" dir="-0.2 0.2 -1" directional="true"/>
    <camera name="top" pos="0.3 0.2 1.2" xyaxes="1 0 0 0 1 0"/>
    <geom name="table" type="plane" size="1.5 1.5 0.05" contype="0" conaffinity="1" condim="3"
          friction="0.35 0.005 0.0001" rgba="0.85 0.85 0.8 1"/>

    <body name="slider" pos="0 0 0">
      <joint name="slider_x" type="slide" axis="1 0 0"/>
      <joint name="slider_y" type="slide" axis="0 1 0"/>
      <joint name="slider_z" type="slide" axis="0 0 1"/>
      <joint name="slider_yaw" type="hinge" axis="0 0 1"/>
      <geom name="slider_box" type="box" size="0.045 0.045 0.02" pos="0 0 0.024" mass="0.95"
            contype="2" conaffinity="2" condim="3" friction="0.35 0.005 0.0001"
            rgba="0.2 0.45 0.8 1"/>
      <body name="leg_00" pos="-0.0360 -0.0360 0">
        <joint name="leg_00" class="support"/>
        <geom name="support_00" class="support"/>
      </body>
      <body name="leg_01" pos="-0.0360 -0.0180 0">
        <joint name="leg_01" class="support"/>
        <geom name="support_01" class="support"/>
      </body>
      <body name="leg_02" pos="-0.0360 0.0000 0">
        <joint name="leg_02" class="support"/>
        <geom name="support_02" class="support"/>
      </body>
      <body name="leg_03" pos="-0.0360 0.0180 0">
        <joint name="leg_03" class="support"/>
        <geom name="support_03" class="support"/>
      </body>
      <body name="leg_04" pos="-0.0360 0.0360 0">
        <joint name="leg_04" class="support"/>
        <geom name="support_04" class="support"/>
      </body>
      <body name="leg_10" pos="-0.0180 -0.0360 0">
        <joint name="leg_10" class="support"/>
        <geom name="support_10" class="support"/>
      </body>
      <body name="leg_11" pos="-0.0180 -0.0180 0">
        <joint name="leg_11" class="support"/>
        <geom name="support_11" class="support"/>
      </body>
      <body name="leg_12" pos="-0.0180 0.0000 0">
        <joint name="leg_12" class="support"/>
        <geom name="support_12" class="support"/>
      </body>
      <body name="leg_13" pos="-0.0180 0.0180 0">
        <joint name="leg_13" class="support"/>
        <geom name="support_13" class="support"/>
      </body>
      <body name="leg_14" pos="-0.0180 0.0360 0">
        <joint name="leg_14" class="support"/>
        <geom name="support_14" class="support"/>
      </body>
      <body name="leg_20" pos="0.0000 -0.0360 0">
        <joint name="leg_20" class="support"/>
        <geom name="support_20" class="support"/>
      </body>
      <body name="leg_21" pos="0.0000 -0.0180 0">
        <joint name="leg_21" class="support"/>
        <geom name="support_21" class="support"/>
      </body>
      <body name="leg_22" pos="0.0000 0.0000 0">
        <joint name="leg_22" class="support"/>
        <geom name="support_22" class="support"/>
      </body>
      <body name="leg_23" pos="0.0000 0.0180 0">
        <joint name="leg_23" class="support"/>
        <geom name="support_23" class="support"/>
      </body>
      <body name="leg_24" pos="0.0000 0.0360 0">
        <joint name="leg_24" class="support"/>
        <geom name="support_24" class="support"/>
      </body>
      <body name="leg_30" pos="0.0180 -0.0360 0">
        <joint name="leg_30" class="support"/>
        <geom name="support_30" class="support"/>
      </body>
      <body name="leg_31" pos="0.0180 -0.0180 0">
        <joint name="leg_31" class="support"/>
        <geom name="support_31" class="support"/>
      </body>
      <body name="leg_32" pos="0.0180 0.0000 0">
        <joint name="leg_32" class="support"/>
        <geom name="support_32" class="support"/>
      </body>
      <body name="leg_33" pos="0.0180 0.0180 0">
        <joint name="leg_33" class="support"/>
        <geom name="support_33" class="support"/>
      </body>
      <body name="leg_34" pos="0.0180 0.0360 0">
        <joint name="leg_34" class="support"/>
        <geom name="support_34" class="support"/>
      </body>
      <body name="leg_40" pos="0.0360 -0.0360 0">
        <joint name="leg_40" class="support"/>
        <geom name="support_40" class="support"/>
      </body>
      <body name="leg_41" pos="0.0360 -0.0180 0">
        <joint name="leg_41" class="support"/>
        <geom name="support_41" class="support"/>
      </body>
      <body name="leg_42" pos="0.0360 0.0000 0">
        <joint name="leg_42" class="support"/>
        <geom name="support_42" class="support"/>
      </body>
      <body name="leg_43" pos="0.0360 0.0180 0">
        <joint name="leg_43" class="support"/>
        <geom name="support_43" class="support"/>
      </body>
      <body name="leg_44" pos="0.0360 0.0360 0">
        <joint name="leg_44" class="support"/>
        <geom name="support_44" class="support"/>
      </body>
    </body>

    <body name="pusher" pos="-0.2 0 0.02">
      <joint name="pusher_x" class="pusher_axis" axis="1 0 0"/>
      <joint name="pusher_y" class="pusher_axis" axis="0 1 0"/>
      <geom name="pusher_tip" type="sphere" size="0.01" mass="0.1" contype="0" conaffinity="0"
            rgba="0.9 0.6 0.1 1"/>
      <geom name="pusher_rod" type="cylinder" size="0.01 0.06" pos="0 0 0.07" mass="0"
            contype="0" conaffinity="0" rgba="0.9 0.6 0.1 1"/>
    </body>
  </worldbody>

  <contact>
    <pair name="pusher_slider" geom1="pusher_tip" geom2="slider_box" condim="3"
          friction="0.3 0.3 0.005 0.0001 0.0001" solref="0.005 1"/>
  </contact>

  <actuator>
    <position name="pusher_x_pos" joint="pusher_x" kp="10000"/>
    <position name="pusher_y_pos" joint="pusher_y" kp="10000"/>
    <velocity name="pusher_x_vel" joint="pusher_x" kv="60"/>
    <velocity name="pusher_y_vel" joint="pusher_y" kv="60"/>
  </actuator>
</mujoco>
