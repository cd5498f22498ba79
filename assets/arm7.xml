<!--
  arm7: the arm of arm7_robot.xml (whose comment gives its sources) on a
  floor, with Franka's "ready" pose as keyframe "home".
-->
<mujoco model="arm7">
  <include file="arm7_robot.xml"/>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.3 0.3 0.3 1"/>
  </worldbody>

  <keyframe>
    <!-- Franka's "ready" pose -->
    <key name="home" qpos="0 -0.785398 0 -2.356194 0 1.570796 0.785398"/>
  </keyframe>
</mujoco>
