<!-- A mocap target body: MuJoCo moves it at run time, the robot model would hold it fixed. -->
<mujoco><worldbody><body name="target" mocap="true"><geom type="sphere" size="0.02"/></body>
  <body name="b"><joint name="j"/>
    <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" density="1000"/></body>
</worldbody></mujoco>
