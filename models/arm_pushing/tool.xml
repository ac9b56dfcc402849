<!-- The pusher tool of tasks/arm_pushing: a rigid rod with a round tip, fixed to the panda's
hand (body panda_hand of example-robot-data's panda URDF, fingers locked closed).

The tool's frame is the hand frame: z along the hand's approach axis, so a hand pointing down
holds the tool vertical with the tip lowest. The tip sphere keeps the point pusher's name
(pusher_tip), so the pusher-slider world of models/pusher_slider/ (its contact pair
"pusher_slider", friction 0.3, stiff solref) applies to it unchanged; tasks/arm_pushing/model.py
removes that world's free pusher and attaches the arm in its place (see README.md).

- rod: capsule of radius 0.006 m from the hand to the tip, thinner than the tip (0.01 m), so
  with the tool vertical the rod cannot touch a vertical face the tip does not touch;
- tip: sphere of radius 0.01 m (the point pusher's radius) 0.25 m from the hand origin, so the
  hand and the closed fingers (to 0.112 m) stay 0.11-0.14 m above the slider's top when the
  tip is at the slider's mid-height.
-->
<mujoco model="pusher_tool">
  <worldbody>
    <body name="pusher_tool">
      <geom name="tool_rod" type="capsule" fromto="0 0 0.02 0 0 0.25" size="0.006" mass="0.1"
            contype="1" conaffinity="2" rgba="0.9 0.6 0.1 1"/>
      <geom name="pusher_tip" type="sphere" pos="0 0 0.25" size="0.01" mass="0.02"
            contype="0" conaffinity="0" rgba="0.9 0.6 0.1 1"/>
      <site name="tool_tip" pos="0 0 0.25" size="0.004"/>
    </body>
  </worldbody>
</mujoco>
