<!-- A NaN mass: MuJoCo only warns and uses the density instead; the toolkit refuses. -->
<mujoco><worldbody><body name="link"><joint name="j"/>
  <geom name="g" type="sphere" size="0.1" mass="nan"/></body></worldbody></mujoco>
